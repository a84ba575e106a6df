# A bump on the near right part of the cloth, whose edge the free (left) arm cannot reach with the gripper
# down (issue 11: "left arm cannot reach (0.282, -0.233)", and nothing else was tried): another direction,
# another gripper yaw or the iron arm (the iron set on its rest and taken back) pulls it, then the wrinkle is ironed.
format: ironing-scenario/1
seed: 21
cloth:
  size: [0.60, 0.50]
  albedo: {base: 0.7, texture: weave, contrast: 0.05}
bumps:
  - {center: [0.21, -0.15], sigma: [0.05, 0.02], angle_deg: 0, height: 0.014}
wrinkles:
  - {p0: [-0.18, 0.10], p1: [-0.05, 0.13], height: 0.003, width: 0.006}
