# A tree that never ends by itself: a sweep's --timeout test (no hardware, simulated clock).
format: ironing-tree/1
doc: RUNNING on every tick, until halted.
main: main
hardware: none
trees:
  main:
    root: {type: Running, ports: {message: "still going"}}
