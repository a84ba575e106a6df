# The default profile: the simulated world of a scenario. The mount and the lights run the real
# CANopen driver code (CiA 402 drives, CiA 401 output module) against simulated nodes on python-can's
# in-process virtual bus, bound to the world's mount mechanics and lamps; camera and robot stay direct.
# (trees/hardware/sim_direct.yaml has all four roles simulated without a bus.)
format: ironing-hardware/1
clock: sim
devices:
  mount:
    driver: cia402_mount
    params:
      interface: virtual
      channel: ironing-sim
      simulate: true              # start simulated CiA 402 nodes on the bus, bound to the world's mount
      axes:                       # a 4096-count encoder behind a 50:1 gear: 32595.9 counts/rad
        pan:  {node_id: 11, counts_per_rad: 32595.9, min: -0.5, max: 0.5, velocity: 1.0, acceleration: 4.0}
        tilt: {node_id: 12, counts_per_rad: 32595.9, min: -0.5, max: 0.5, velocity: 1.0, acceleration: 4.0}
  lights:
    driver: cia401_lights
    params: {interface: virtual, channel: ironing-sim, simulate: true, node_id: 20}
  camera:
    driver: sim_camera
    params:
      # the calibrated mount model the camera reports poses with (the true one is the scenario's)
      mount_model: {pivot: [0.0, 0.0, 0.86], pivot_to_camera: 0.06}
  robot:
    driver: sim_baxter
