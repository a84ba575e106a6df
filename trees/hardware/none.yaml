# No devices: trees that need no hardware (trees/demo.yaml, tests) run on a simulated clock.
format: ironing-hardware/1
clock: sim
devices: {}
