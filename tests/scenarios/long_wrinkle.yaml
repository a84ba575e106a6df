# One long wrinkle (50 cm > twice the iron): split into two slides.
format: ironing-scenario/1
seed: 3
cloth:
  size: [0.60, 0.50]
  albedo: {base: 0.72, texture: weave, contrast: 0.05}
wrinkles:
  - {p0: [-0.24, -0.05], p1: [0.24, 0.07], height: 0.003, width: 0.007}
