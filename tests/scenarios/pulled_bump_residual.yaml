# ironing sim random 24 with its first two wrinkles (the three others are too faint for the scan): a small,
# sharp bump (8.9 mm, sigma 16 x 12 mm) that the scan sees wider (sigma ~4 cm across), so its excess length is
# underestimated ~3x. Pulled by the estimate plus 2 mm it kept 2.5 mm -- under the 3 mm the scan detects -- and
# the iron then pressed on it, ironing the two wrinkles beside it (issue 11: a contact on a bump). The pull now
# takes at least 5 mm more than the estimate: the bump is flat after it, and nothing is ironed over it.
format: ironing-scenario/1
seed: 24
cloth:
  size: [0.466, 0.381]
  thickness: 0.001
  albedo: {base: 0.723, texture: print, contrast: 0.593}
  table_albedo: 0.356
  pose:
    offset: [0.0008, 0.0065]
    angle_deg: 2.241983852346911
bumps:
- center: [-0.0308, 0.1032]
  sigma: [0.0543, 0.0515]
  angle_deg: 128.18899342020933
  height: 0.026
- center: [-0.0467, -0.104]
  sigma: [0.0164, 0.012]
  angle_deg: 59.831690714331344
  height: 0.0089
wrinkles:
- polyline:
  - [-0.1687, -0.147]
  - [-0.1544, -0.1511]
  - [-0.14, -0.1546]
  - [-0.1255, -0.1576]
  - [-0.1111, -0.1601]
  - [-0.0966, -0.162]
  - [-0.082, -0.1634]
  - [-0.0674, -0.1643]
  - [-0.0528, -0.1646]
  - [-0.0381, -0.1644]
  - [-0.0233, -0.1637]
  - [-0.0086, -0.1625]
  - [0.0062, -0.1606]
  height: 0.00514
  width: 0.0095
- polyline:
  - [-0.0876, -0.1404]
  - [-0.095, -0.1337]
  - [-0.1017, -0.1267]
  - [-0.108, -0.1194]
  - [-0.1138, -0.1119]
  - [-0.1191, -0.1041]
  - [-0.1239, -0.096]
  - [-0.1283, -0.0877]
  - [-0.1321, -0.0791]
  - [-0.1355, -0.0702]
  - [-0.1384, -0.061]
  - [-0.1408, -0.0516]
  - [-0.1426, -0.0418]
  height: 0.00525
  width: 0.0108
sensors: {depth_noise: kinect, depth_noise_scale: 1.155, smoothing_px: 1.5, holes: 0.004, image_noise: 0.0069, dropout_blobs: 29}
lights:
  positions:
  - [-0.8451, -0.0827, 0.08]
  - [-0.0339, 0.7478, 0.0918]
  power: [0.2289, 0.2223]
  ambient: 0.0433
physics: {press_threshold: 0.003, press_tau_s: 0.6, slide_pass_factor: 0.08, scorch_time_s: 8.0, dwell_radius: 0.02,
  crease_ratio: 0.3, grasp_height: 0.03, grasp_margin: 0.04, on_bump_mahalanobis: 2.5}
