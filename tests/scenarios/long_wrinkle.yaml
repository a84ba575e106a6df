# One long wrinkle (56 cm, well over twice the iron): split into two slides.
format: ironing-scenario/1
seed: 3
cloth:
  size: [0.60, 0.50]
  albedo: {base: 0.72, texture: weave, contrast: 0.05}
wrinkles:
  - {p0: [-0.27, -0.06], p1: [0.27, 0.09], height: 0.003, width: 0.007}
