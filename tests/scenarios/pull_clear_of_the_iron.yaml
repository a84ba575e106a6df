# A bump right of the middle, elongated across the table: its pull to the near (+x) edge would bring the free
# arm's fingers within 3 cm of the parked iron (issue 11: found while executing, and the pull skipped). The
# clearance is checked while planning: the pull goes another way, or the iron arm does it.
format: ironing-scenario/1
seed: 22
cloth:
  size: [0.60, 0.50]
  albedo: {base: 0.7, texture: weave, contrast: 0.05}
bumps:
  - {center: [0.14, 0.02], sigma: [0.06, 0.02], angle_deg: 90, height: 0.015}
wrinkles:
  - {p0: [-0.20, -0.12], p1: [-0.08, -0.15], height: 0.003, width: 0.006}
