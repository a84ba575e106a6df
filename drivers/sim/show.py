"""A picture of a scenario for its author: height map and albedo in the table frame, wrinkles, bumps and the
cloth's outline marked."""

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
    outline = cloth.outline.polygon()
    lo, hi = outline.min(axis=0) - 0.02, outline.max(axis=0) + 0.02
    x = np.arange(lo[0], hi[0], 0.0015)
    y = np.arange(lo[1], hi[1], 0.0015)
    P = np.stack(np.meshgrid(x, y), -1).reshape(-1, 2)  # the table frame: a posed cloth shows turned
    Z = cloth.features_at(P).reshape(len(y), len(x))
    extent = (x[0], x[-1], y[0], y[-1])
    fig, axes = plt.subplots(1, 2, figsize=(12, 5), constrained_layout=True)
    im = axes[0].imshow(Z * 1000, origin="lower", extent=extent, cmap="viridis")
    fig.colorbar(im, ax=axes[0], label="height above the cloth (mm)")
    axes[0].set_title("height map")
    im = axes[1].imshow(cloth.albedo_at(P).reshape(len(y), len(x)), origin="lower", extent=extent, cmap="gray",
                        vmin=0, vmax=1)
    fig.colorbar(im, ax=axes[1], label="albedo")
    axes[1].set_title(f"albedo ({cloth.texture})")
    ring = np.vstack([outline, outline[:1]])
    for ax in axes:
        ax.plot(ring[:, 0], ring[:, 1], color="white", lw=0.8)
        for i, w in enumerate(cloth.wrinkles):
            color = "orange" if w.on_bump is not None else "red"
            ax.plot(w.path[:, 0], w.path[:, 1], color=color, lw=1)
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
    fig.suptitle(f"{scenario.source}: red = permanent wrinkle, orange = rides on a bump, cyan = bump (2 sigma), "
                 "white = cloth outline")
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out
