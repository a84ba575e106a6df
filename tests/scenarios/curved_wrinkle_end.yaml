# The curved wrinkle of sweep seed 1144 (ironing sweep trees/ironing.yaml --random 107 --seed 1043), alone: a
# 5.2 mm arc 21 cm long. Perception reported its 16 cm chord only (the piece along the arc's end suppressed by
# it), the press left its last 2 cm standing, and the re-scan dropped that stub as shorter than
# min_wrinkle_length: clear, with the wrinkle left. The suppressed piece's end beyond the chord is kept now.
format: ironing-scenario/1
seed: 1144
cloth:
  size: [0.55, 0.372]
  thickness: 0.001
  albedo: {base: 0.572, texture: none, contrast: 0.08}
  table_albedo: 0.354
  pose:
    offset: [0.0006, -0.0214]
    angle_deg: 8.290699295543012
bumps: []
wrinkles:
- polyline:
  - [0.206, -0.0332]
  - [0.1913, -0.0227]
  - [0.1773, -0.0116]
  - [0.164, 0.0001]
  - [0.1514, 0.0124]
  - [0.1395, 0.0251]
  - [0.1282, 0.0384]
  - [0.1176, 0.0523]
  - [0.1077, 0.0666]
  - [0.0984, 0.0815]
  - [0.0898, 0.097]
  - [0.0819, 0.113]
  - [0.0747, 0.1296]
  height: 0.00519
  width: 0.0064
sensors: {depth_noise: kinect, depth_noise_scale: 1.01, smoothing_px: 1.5, holes: 0.004, image_noise: 0.0122, dropout_blobs: 0}
lights:
  positions:
  - [-0.8586, 0.0303, 0.1767]
  - [0.1094, 0.8114, 0.1984]
  power: 0.2648
  ambient: 0.0488
physics: {press_threshold: 0.003, press_tau_s: 0.6, slide_pass_factor: 0.08, scorch_time_s: 8.0, dwell_radius: 0.02,
  crease_ratio: 0.3, grasp_height: 0.03, grasp_margin: 0.04, on_bump_mahalanobis: 2.5}
