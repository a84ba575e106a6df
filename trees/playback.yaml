# The scan part of the mission on a recorded scan (the `playback` hardware profile): scan, then analyse.
# For trees and perception without hardware:
#   ironing sim render tests/scenarios/six_wrinkles.yaml --out scan    # or a scan recorded on the rig
#   ironing run trees/playback.yaml --hardware playback --fast        # the profile reads ../../scan
format: ironing-tree/1
doc: Scan a recorded cloth and analyse it (no robot).
main: Playback
hardware: playback
include: [scan.yaml]
trees:
  Playback:
    root:
      type: sequence
      memory: true
      children:
        - type: subtree
          name: scan
          tree: Scan
          ports: {depth_frames: "{depth_frames}", light_images: "{light_images}", references: "{references}"}
        - type: AnalyzeSurface
          name: analyse
          ports: {depth_frames: "{depth_frames}", light_images: "{light_images}", references: "{references}",
                  analysis: "{analysis}", pull_count: "{pull_count}", iron_count: "{iron_count}"}
