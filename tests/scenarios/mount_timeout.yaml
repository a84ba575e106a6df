# The mount stops answering for 1.5 s during the first sweep: the scan is retried once it answers again.
format: ironing-scenario/1
seed: 10
cloth:
  size: [0.60, 0.50]
  albedo: {base: 0.7, texture: weave, contrast: 0.05}
wrinkles:
  - {p0: [0.02, 0.05], p1: [0.12, 0.08], height: 0.003, width: 0.006}
faults:
  - {device: mount, kind: timeout, at_s: 2.0, for_s: 1.5}
