# All four roles simulated directly on the world of a scenario (no CAN bus).
# Run with a scenario: ironing run TREE --hardware sim_direct --scenario FILE
format: ironing-hardware/1
clock: sim
devices:
  mount:
    driver: sim_mount
    params: {velocity: 1.0, acceleration: 4.0, limits: {pan: [-0.5, 0.5], tilt: [-0.5, 0.5]}}
  lights:
    driver: sim_lights
  camera:
    driver: sim_camera
    params:
      # the calibrated mount model the camera reports poses with (the true one is the scenario's)
      mount_model: {pivot: [0.0, 0.0, 0.86], pivot_to_camera: 0.06}
  robot:
    driver: sim_baxter
