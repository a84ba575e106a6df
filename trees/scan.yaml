# The surface scan: the curvature scan (depth frames while both mount axes turn) and the discontinuity
# scan (one image under each lamp). Included by ironing.yaml.
format: ironing-tree/1
trees:
  Scan:
    doc: Curvature scan, then discontinuity scan.
    ports:
      depth_frames: {direction: out, type: list, doc: depth frames of the sweep}
      light_images: {direction: out, type: list, doc: images under lamp 1 and lamp 2}
      references: {direction: out, type: list, doc: bare-table references under each lamp}
    root:
      type: sequence
      memory: true
      children:
        - {type: ResetMount, name: ready, ports: {timeout: 3.0}}
        - type: MountSweep
          name: sweep
          ports: {frames: 12, amplitude: 0.12, turns: 2.0, move_timeout: 5.0, depth_frames: "{depth_frames}"}
        - type: CaptureLights
          name: lights
          ports: {light_images: "{light_images}", references: "{references}"}
