# A cloth larger than the work area: none of its edges is seen, and a pull where it meets the work area's border
# grasps no edge (the edge lies beyond), so its bump cannot be pulled. Everything else is still done (issue 11:
# the mission stopped with every wrinkle on the cloth): the wrinkles clear of the bump's keep-out are ironed, and
# the mission ends "left: 2": the bump and why (check "tried"), and the cloth beyond the work area, which was not
# scanned (check "work_area", issue 12 item 7).
format: ironing-scenario/1
seed: 24
cloth:
  size: [0.72, 0.62]
  albedo: {base: 0.7, texture: weave, contrast: 0.05}
bumps:
  - {center: [-0.12, 0.06], sigma: [0.05, 0.022], angle_deg: 90, height: 0.015}
wrinkles:
  - {p0: [0.08, -0.14], p1: [0.20, -0.10], height: 0.003, width: 0.006}
  - {p0: [0.10, 0.12], p1: [0.22, 0.15], height: 0.003, width: 0.006}
