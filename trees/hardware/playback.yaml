# Offline playback of a recorded scan: the scan part of a tree (trees/scan.yaml's Scan, AnalyzeSurface)
# runs on a scan directory instead of the rig, for debugging trees and perception without hardware.
#   ironing sim render tests/scenarios/six_wrinkles.yaml --out scan      # or a scan recorded on the rig
#   ironing run MY_TREE.yaml --hardware playback --fast
# The camera serves the recorded depth frame nearest to the mount's angles and the image of the lamp that
# is on; the mount runs the real CiA 402 driver against simulated drives on python-can's virtual bus
# (on their own mechanics: no simulated world is built, so no ground truth is reported); the lamps have
# no hardware behind them. No robot: a tree that moves the iron fails at setup, naming the node.
# For another scan directory, copy this file and change camera.params.scan (relative to the copy).
format: ironing-hardware/1
clock: sim
devices:
  mount:
    driver: cia402_mount
    params:
      interface: virtual
      channel: ironing-playback
      simulate: true
      axes:
        pan:  {node_id: 11, counts_per_rad: 32595.9, min: -0.5, max: 0.5, velocity: 1.0, acceleration: 4.0}
        tilt: {node_id: 12, counts_per_rad: 32595.9, min: -0.5, max: 0.5, velocity: 1.0, acceleration: 4.0}
  lights:
    driver: recorded_lights
  camera:
    driver: recorded
    params:
      scan: ../../scan            # relative to this file: the repository's scan/ directory
      select: nearest
