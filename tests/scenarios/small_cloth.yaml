# A 44 x 38 cm cloth in the middle of the 60 x 50 cm work area: its bump is pulled at the cloth's own edge
# (issue 11: pulls grasped the edge of the work area, 8 pulls "done", none in the world).
format: ironing-scenario/1
seed: 23
cloth:
  size: [0.44, 0.38]
  albedo: {base: 0.65, texture: weave, contrast: 0.06}
bumps:
  - {center: [-0.04, 0.07], sigma: [0.05, 0.02], angle_deg: 10, height: 0.014}
wrinkles:
  - {p0: [0.05, -0.12], p1: [0.16, -0.09], height: 0.003, width: 0.006}
