# An e-stop during the slide along a long wrinkle: the arm freezes, the e-stop cuts the iron's heat and the
# mission ends (exit 3); the iron stays down, cold, until the operator resets the robot after the release
# and lifts it (no scorch, nothing ironed twice).
format: ironing-scenario/1
seed: 14
cloth:
  size: [0.60, 0.50]
  albedo: {base: 0.7, texture: weave, contrast: 0.05}
wrinkles:
  - {p0: [-0.20, -0.05], p1: [0.05, 0.02], height: 0.003, width: 0.007}
faults:
  - {device: robot, kind: estop, at_s: 14.0, for_s: 2.0}
