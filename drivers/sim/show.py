"""A picture of a scenario for its author: height map and albedo, wrinkles and bumps marked."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .cloth import Cloth
from .scenario import Scenario


def draw_scenario(scenario: Scenario, out: Path, cloth: Cloth | None = None) -> Path:
    """Write a PNG with two panels (height in mm, albedo); returns ``out``. Raises OSError if it cannot write."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cloth = cloth or Cloth.from_scenario(scenario)
    x, y, Z = cloth.height_map()
    extent = (x[0], x[-1], y[0], y[-1])
    fig, axes = plt.subplots(1, 2, figsize=(12, 5), constrained_layout=True)
    im = axes[0].imshow((Z - cloth.thickness) * 1000, origin="lower", extent=extent, cmap="viridis")
    fig.colorbar(im, ax=axes[0], label="height above the cloth (mm)")
    axes[0].set_title("height map")
    im = axes[1].imshow(cloth.albedo_map(), origin="lower", extent=extent, cmap="gray", vmin=0, vmax=1)
    fig.colorbar(im, ax=axes[1], label="albedo")
    axes[1].set_title(f"albedo ({cloth.texture})")
    for ax in axes:
        for i, w in enumerate(cloth.wrinkles):
            color = "orange" if w.on_bump is not None else "red"
            ax.plot([w.p0[0], w.p1[0]], [w.p0[1], w.p1[1]], color=color, lw=1)
            ax.annotate(f"w{i}", w.p1, color=color, fontsize=8)
        for i, b in enumerate(cloth.bumps):
            t = np.linspace(0, 2 * np.pi, 60)
            a1, a2 = b.axes
            ring = np.array(b.spec.center) + 2 * (np.outer(np.cos(t) * b.spec.sigma[0], a1)
                                                  + np.outer(np.sin(t) * b.spec.sigma[1], a2))
            ax.plot(ring[:, 0], ring[:, 1], color="cyan", lw=1)
            ax.annotate(f"b{i}", b.spec.center, color="cyan", fontsize=8)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    fig.suptitle(f"{scenario.source}: red = permanent wrinkle, orange = rides on a bump, cyan = bump (2 sigma)")
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out
