# The fault matrix's mission (tests/safety/test_fault_matrix.py): one bump to pull at the left edge, then a
# short wrinkle (a static press) and a long one (a slide) with a transit between them; three iterations.
format: ironing-scenario/1
seed: 21
cloth:
  size: [0.60, 0.50]
  albedo: {base: 0.7, texture: weave, contrast: 0.06}
bumps:
  - {center: [-0.17, 0.06], sigma: [0.05, 0.022], angle_deg: 90, height: 0.016}
wrinkles:
  - {p0: [0.17, 0.02], p1: [0.25, 0.035], height: 0.003, width: 0.006}
  - {p0: [0.04, 0.10], p1: [0.20, 0.15], height: 0.003, width: 0.007}
