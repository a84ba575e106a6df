# Lamp 2 is dead from the start: the discontinuity scan cannot be made; the mission stops safely, naming the lamp.
format: ironing-scenario/1
seed: 12
cloth:
  size: [0.60, 0.50]
  albedo: {base: 0.7, texture: weave, contrast: 0.05}
wrinkles:
  - {p0: [0.02, 0.05], p1: [0.12, 0.08], height: 0.003, width: 0.006}
faults:
  - {device: lights, kind: dead, light: 2, at_s: 0.0}
