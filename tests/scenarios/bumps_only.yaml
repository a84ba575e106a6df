# Two smooth bumps and no wrinkle: they are pulled out at the edge; the iron never touches the cloth.
format: ironing-scenario/1
seed: 5
cloth:
  size: [0.60, 0.50]
  albedo: {base: 0.7, texture: weave, contrast: 0.05}
bumps:
  - {center: [-0.15, 0.05], sigma: [0.05, 0.022], angle_deg: 90, height: 0.015}
  - {center: [0.10, -0.12], sigma: [0.05, 0.02], angle_deg: 0, height: 0.012}
