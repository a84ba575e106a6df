"""Scenario sweeps: ``ironing sweep`` runs one mission per scenario, on a process pool or a Ray cluster.

The parts, in the order a sweep uses them:

- :mod:`.jobs`: what one mission is (:class:`~.jobs.MissionJob`: the scenario's text, the tree, the
  profile, the ``ironing run`` command that reproduces it) and the plan of a sweep (random seeds drawn
  and written to ``DIR/scenarios``, or the files listed);
- :mod:`.faults`: the random fault ``--faults random`` adds to a mission;
- :mod:`.backends`: where missions run: a local process pool or Ray, behind one ``submit -> Future``;
- :mod:`.supervisor`: the pool task; it runs each mission in a fresh process forked from a preloaded
  fork server, so a mission that hangs past ``--timeout`` or dies becomes a record, not a lost worker;
- :mod:`.mission`: what that process does: ``ironing run TREE --scenario S --fast`` (the CLI's own
  parser and option mapping), then the record (:mod:`.record`, :mod:`.safety`);
- :mod:`.progress`: the live progress line (a TTY) or one line per mission (a pipe);
- :mod:`.results`: ``sweep.json`` (format ``ironing-sweep/1``, schema ``ironing-sweep-1.schema.json``),
  ``sweep.csv``, ``records.jsonl`` and the totals;
- :mod:`.driver`: the loop that ties them together, Ctrl-C included.

docs/sweeps.md is the user's guide.
"""
