"""The executive: YAML behaviour trees on py_trees, the tree runner, debugger, tick log and the ``ironing`` CLI.

What other code calls:

- :func:`executive.runner.run_tree` runs a tree file to its end and returns a
  :class:`executive.runner.RunResult`; :class:`executive.runner.Session` is the
  same run one tick at a time; :data:`executive.runner.REPORT_CONTRIBUTORS`
  adds figures to ``summary.json``.
- :func:`executive.loader.load_document` validates a tree file (ConfigError
  with every problem); :func:`executive.builder.build_tree` builds its py_trees tree.
- :mod:`executive.registry` maps behaviour type names to skill classes
  (``BUILTIN``, the ``ironing.behaviours`` entry points, :func:`~executive.registry.register`).
- Skills subclass :class:`skills.base.Skill` with ports from :mod:`skills.ports`.

The format is documented in ``docs/trees.md``.
"""
