# A flat cloth: the mission succeeds after one scan, with no contact at all.
format: ironing-scenario/1
seed: 1
cloth:
  size: [0.60, 0.50]
  albedo: {base: 0.7, texture: weave, contrast: 0.06}
bumps: []
wrinkles: []
