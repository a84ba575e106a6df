# A mount drive enters FAULT mid-sweep: one fault reset, the scan is retried.
format: ironing-scenario/1
seed: 11
cloth:
  size: [0.60, 0.50]
  albedo: {base: 0.7, texture: weave, contrast: 0.05}
wrinkles:
  - {p0: [0.02, 0.05], p1: [0.12, 0.08], height: 0.003, width: 0.006}
faults:
  - {device: mount, kind: fault, at_s: 3.0}
