# A tree whose only behaviour kills its own process: a sweep's "the mission's process died" test.
format: ironing-tree/1
doc: SIGKILL on the first tick.
main: main
hardware: none
trees:
  main:
    root: {type: "sweep_test_behaviours:KillSelf"}
