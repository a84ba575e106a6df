# Issue 12 item 7: an 80 x 60 cm cloth on the 60 x 50 cm work area, its only wrinkle beyond the work area (x > 0.30).
format: ironing-scenario/1
seed: 32
cloth:
  size: [0.80, 0.60]
  albedo: {base: 0.7, texture: weave, contrast: 0.05}
wrinkles:
  - {p0: [0.33, -0.08], p1: [0.37, 0.08], height: 0.003, width: 0.006}
