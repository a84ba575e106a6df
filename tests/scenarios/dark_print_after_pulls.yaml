# Random layout 2063 of the mission sweep (ironing sim random 2063): a dark printed cloth, 3 bumps, 8 wrinkles.
# Wrinkle 5, a 2.8 mm arc 11 cm long 1-1.6 cm inside the cloth's top edge, scores S 0.01-0.6 (the print) and
# stands 0.7-1.0 mm on the height evidence's relief. The first scan found it by its height: the bumps' flanks
# (relief 0) held the noise floor at its 0.5 mm minimum. With the bumps pulled the floor, median + 6 robust
# sigmas over the cloth, came out 0.85 mm, though the flat cloth's noise tops at 0.59 mm (4.3 sigma): the arc
# was missed and the mission ended clear with it left. The floor is median + 4.5 sigmas now.
format: ironing-scenario/1
seed: 2063
cloth:
  size: [0.464, 0.313]
  thickness: 0.001
  albedo: {base: 0.284, texture: print, contrast: 0.41}
  table_albedo: 0.561
  pose:
    offset: [-0.0313, 0.0215]
    angle_deg: 8.24887337649846
bumps:
- center: [-0.1655, -0.0296]
  sigma: [0.0582, 0.0542]
  angle_deg: 61.001670531988495
  height: 0.0082
- center: [0.1006, 0.1153]
  sigma: [0.041, 0.0296]
  angle_deg: 92.03421063186414
  height: 0.0299
- center: [0.097, -0.0559]
  sigma: [0.0218, 0.0204]
  angle_deg: 168.0731584970611
  height: 0.0132
wrinkles:
- p0: [-0.17, -0.0509]
  p1: [-0.161, -0.0083]
  height: 0.00272
  width: 0.0075
- p0: [0.1218, -0.0505]
  p1: [0.0722, -0.0613]
  height: 0.00254
  width: 0.0079
- p0: [-0.0559, 0.1582]
  p1: [-0.0063, 0.1485]
  height: 0.00171
  width: 0.0117
- p0: [0.0075, -0.1153]
  p1: [0.0025, 0.0866]
  height: 0.00494
  width: 0.0073
- p0: [0.0219, -0.0495]
  p1: [0.0383, -0.0987]
  height: 0.00499
  width: 0.0097
- polyline:
  - [-0.2456, 0.1335]
  - [-0.2373, 0.1371]
  - [-0.2289, 0.1404]
  - [-0.2204, 0.1433]
  - [-0.2118, 0.1459]
  - [-0.2032, 0.1483]
  - [-0.1945, 0.1503]
  - [-0.1857, 0.152]
  - [-0.1769, 0.1534]
  - [-0.168, 0.1545]
  - [-0.1591, 0.1552]
  - [-0.15, 0.1557]
  - [-0.141, 0.1558]
  height: 0.00279
  width: 0.0075
- p0: [0.2093, -0.0936]
  p1: [0.1837, 0.0203]
  height: 0.00345
  width: 0.0078
- polyline:
  - [0.1877, -0.0935]
  - [0.1825, -0.0855]
  - [0.1779, -0.0774]
  - [0.174, -0.0692]
  - [0.1705, -0.0608]
  - [0.1676, -0.0523]
  - [0.1653, -0.0437]
  - [0.1634, -0.0349]
  - [0.1621, -0.0261]
  - [0.1613, -0.017]
  - [0.1611, -0.0079]
  - [0.1615, 0.0014]
  - [0.1624, 0.0108]
  height: 0.0041
  width: 0.0078
sensors: {depth_noise: kinect, depth_noise_scale: 1.108, smoothing_px: 1.5, holes: 0.004,
  image_noise: 0.022, dropout_blobs: 0}
lights:
  positions:
  - [-0.8357, 0.0938, 0.16]
  - [0.0042, 0.7269, 0.1078]
  power: 0.2355
  ambient: 0.0282
physics: {press_threshold: 0.003, press_tau_s: 0.6, slide_pass_factor: 0.08, scorch_time_s: 8.0,
  dwell_radius: 0.02, crease_ratio: 0.3, grasp_height: 0.03, grasp_margin: 0.04, on_bump_mahalanobis: 2.5}
