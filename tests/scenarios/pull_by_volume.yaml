# A low, wide bump: 4.5 mm high (below the 5 mm pull height) but about 30 cm^3 (perception sees about 20). With the analysis' pull_volume set (trees/pull_volume.yaml),
# it keeps the cloth from being clear, so it is pulled (issue 11: the planners ignored pull_volume and the
# mission looped to its iteration limit).
format: ironing-scenario/1
seed: 25
cloth:
  size: [0.60, 0.50]
  albedo: {base: 0.7, texture: weave, contrast: 0.05}
bumps:
  - {center: [-0.10, 0.02], sigma: [0.035, 0.03], angle_deg: 0, height: 0.0045}
