# Striped cloth with one wrinkle across the stripes.
format: ironing-scenario/1
seed: 9
cloth:
  size: [0.60, 0.50]
  albedo: {base: 0.6, texture: stripes, contrast: 0.2}
wrinkles:
  - {p0: [-0.10, -0.05], p1: [0.08, 0.05], height: 0.003, width: 0.006}
