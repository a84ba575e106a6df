# The sim profile with Baxter standing 25 cm further right: the far left corner of the cloth is out of the
# iron arm's reach (used by unreachable.yaml).
format: ironing-hardware/1
clock: sim
rig:
  robot_base: {xyz: [0.10, -0.50, 0.20], yaw: 1.5707963}
devices:
  mount: {driver: sim_mount, params: {velocity: 1.0, acceleration: 4.0, limits: {pan: [-0.5, 0.5], tilt: [-0.5, 0.5]}}}
  lights: {driver: sim_lights}
  camera: {driver: sim_camera, params: {mount_model: {pivot: [0.0, 0.0, 0.86], pivot_to_camera: 0.06}}}
  robot: {driver: sim_baxter}
