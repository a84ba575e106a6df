# Issue 12 item 7: a wrinkle 5 mm inside the cloth's edge (the cloth fills the 60 x 50 cm work area).
format: ironing-scenario/1
seed: 31
cloth:
  size: [0.60, 0.50]
  albedo: {base: 0.7, texture: weave, contrast: 0.05}
wrinkles:
  - {p0: [-0.12, 0.245], p1: [0.06, 0.245], height: 0.003, width: 0.006}
