# The camera drops its first three frames: each is asked again, the mission goes on.
format: ironing-scenario/1
seed: 13
cloth:
  size: [0.60, 0.50]
  albedo: {base: 0.7, texture: weave, contrast: 0.05}
wrinkles:
  - {p0: [0.02, 0.05], p1: [0.12, 0.08], height: 0.003, width: 0.006}
faults:
  - {device: camera, kind: drop_frames, at_s: 0.0, count: 3}
