# Printed cloth: albedo edges change with the print, not with the light, and are not wrinkles.
format: ironing-scenario/1
seed: 8
cloth:
  size: [0.60, 0.50]
  albedo: {base: 0.6, texture: print, contrast: 0.25}
wrinkles:
  - {p0: [-0.15, 0.10], p1: [0.00, 0.14], height: 0.003, width: 0.006}
  - {p0: [0.05, -0.10], p1: [0.20, -0.06], height: 0.003, width: 0.006}
