# One short wrinkle (10 cm < 70% of the 24 cm iron): a static press.
format: ironing-scenario/1
seed: 2
cloth:
  size: [0.60, 0.50]
  albedo: {base: 0.7, texture: weave, contrast: 0.05}
wrinkles:
  - {p0: [0.02, 0.05], p1: [0.12, 0.08], height: 0.003, width: 0.006}
