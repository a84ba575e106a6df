# The default scenario (trees/scenarios/default.yaml) on trees/hardware/lab_emulated.yaml: the lab rig's real drivers
# (CiA 402 mount, CiA 401 lights, Baxter over rosbridge) against emulated devices, end to end.
format: ironing-scenario/1
seed: 7
cloth:
  size: [0.60, 0.50]
  albedo: {base: 0.7, texture: weave, contrast: 0.06}
bumps:
  # elongated along y: pull it across, towards -x, at the left edge
  - {center: [-0.17, 0.06], sigma: [0.05, 0.022], angle_deg: 90, height: 0.016}
  # elongated along x: pull it towards the robot (-y) at the near edge
  - {center: [-0.06, -0.13], sigma: [0.045, 0.02], angle_deg: 0, height: 0.012}
wrinkles:
  - {p0: [0.04, 0.10], p1: [0.20, 0.15], height: 0.003, width: 0.007}    # long: a slide
  - {p0: [0.10, -0.04], p1: [0.22, -0.12], height: 0.0025, width: 0.006} # a slide
  - {p0: [0.17, 0.02], p1: [0.25, 0.035], height: 0.003, width: 0.006}   # short: a static press
  - {p0: [-0.17, 0.02], p1: [-0.165, 0.11], height: 0.002, width: 0.005} # rides on the first bump
sensors:
  depth_noise: kinect
  image_noise: 0.01
