# A fold riding on a bump: never ironed (it is part of the bump), gone once the bump is pulled.
format: ironing-scenario/1
seed: 7
cloth:
  size: [0.60, 0.50]
  albedo: {base: 0.7, texture: weave, contrast: 0.05}
bumps:
  - {center: [-0.12, 0.04], sigma: [0.055, 0.024], angle_deg: 90, height: 0.016}
wrinkles:
  - {p0: [-0.12, -0.01], p1: [-0.115, 0.09], height: 0.002, width: 0.005}
