# Six wrinkles over the cloth: the order is optimised (order and direction) and all are removed.
format: ironing-scenario/1
seed: 4
cloth:
  size: [0.60, 0.50]
  albedo: {base: 0.7, texture: weave, contrast: 0.05}
wrinkles:
  - {p0: [-0.22, 0.15], p1: [-0.10, 0.18], height: 0.003, width: 0.006}
  - {p0: [0.05, 0.17], p1: [0.20, 0.12], height: 0.003, width: 0.006}
  - {p0: [-0.20, -0.02], p1: [-0.18, -0.15], height: 0.0028, width: 0.006}
  - {p0: [-0.02, 0.02], p1: [0.10, -0.04], height: 0.003, width: 0.006}
  - {p0: [0.15, -0.05], p1: [0.24, -0.17], height: 0.003, width: 0.007}
  - {p0: [-0.08, -0.17], p1: [0.05, -0.19], height: 0.0028, width: 0.006}
