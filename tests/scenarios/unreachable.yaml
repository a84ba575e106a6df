# Three wrinkles, one in the far left corner that the iron arm cannot reach (with hardware/far_robot.yaml):
# the two others are ironed, the third is reported and the mission ends with "left: 1".
format: ironing-scenario/1
seed: 15
cloth:
  size: [0.60, 0.50]
  albedo: {base: 0.7, texture: weave, contrast: 0.05}
wrinkles:
  - {p0: [-0.27, 0.16], p1: [-0.17, 0.19], height: 0.003, width: 0.006}
  - {p0: [0.05, 0.00], p1: [0.15, 0.05], height: 0.003, width: 0.006}
  - {p0: [0.00, -0.15], p1: [0.12, -0.12], height: 0.003, width: 0.006}
