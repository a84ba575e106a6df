"""The executive: YAML behaviour trees on py_trees, the tree runner, debugger, tick log and the ``ironing`` CLI."""
