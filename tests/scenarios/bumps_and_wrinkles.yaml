# Bumps and wrinkles: the bumps are pulled first (ironing a bump makes new wrinkles), then the wrinkles ironed.
format: ironing-scenario/1
seed: 6
cloth:
  size: [0.60, 0.50]
  albedo: {base: 0.7, texture: weave, contrast: 0.06}
bumps:
  - {center: [-0.17, 0.06], sigma: [0.05, 0.022], angle_deg: 90, height: 0.016}
wrinkles:
  - {p0: [0.04, 0.10], p1: [0.20, 0.15], height: 0.003, width: 0.007}
  - {p0: [0.10, -0.04], p1: [0.22, -0.12], height: 0.0025, width: 0.006}
