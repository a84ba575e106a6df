"""A figure like the paper's Fig. 5 from an :class:`perception.analysis.Analysis` (matplotlib, no display).

Panels, all in the table frame (x right, y away from the robot): (A) the fused height map with the bump
regions and the GMM's 1- and 2-sigma ellipses; (B) the discontinuity image sqrt(I1'^2 + I2'^2);
(C) the classifier's score S over it; (D) the final wrinkles on the discontinuity image, green at or
above the ironing threshold, orange below, each labelled with P = Q * R, and the cloth's outline (cyan: its
seen edges; dotted: clipped edges, where the cloth runs beyond the work area or out of view).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np


def save_figure(analysis, path: str | Path) -> Path:
    """Write the PNG; returns its path. Raises OSError when the file cannot be written."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.patches import Ellipse

    hm = analysis.height_map
    (x0, y0) = hm.origin
    h, w = hm.shape
    ext = (x0, x0 + w * hm.cell, y0, y0 + h * hm.cell)
    disc = analysis.discontinuity
    comb = np.where(disc.valid, disc.combined, np.nan)
    lo, hi = np.nanpercentile(comb, [1, 99]) if np.isfinite(comb).any() else (0, 1)

    fig, axes = plt.subplots(2, 2, figsize=(12, 9.5), constrained_layout=True)
    ax = axes[0, 0]
    im = ax.imshow(hm.height * 1000, origin="lower", extent=ext, cmap="viridis")
    fig.colorbar(im, ax=ax, label="height (mm)", shrink=0.8)
    for b in analysis.bumps:
        if b.region is not None:
            ax.contour(np.linspace(ext[0], ext[1], w), np.linspace(ext[2], ext[3], h), b.region.astype(float),
                       levels=[0.5], colors="white", linewidths=0.8)
        for k, style in ((1, "-"), (2, "--")):
            ax.add_patch(Ellipse(b.center, 2 * k * b.axes[0], 2 * k * b.axes[1], angle=math.degrees(b.angle),
                                 fill=False, color="red", ls=style, lw=1.2))
        ax.annotate(f"h={b.height * 1000:.0f} mm\nV={b.volume * 1e6:.0f} cm3", b.center, color="white", fontsize=7,
                    ha="center")
    ax.set_title("(A) fused height map, bump regions, GMM (1, 2 sigma)")
    ax = axes[0, 1]
    ax.imshow(comb, origin="lower", extent=ext, cmap="gray", vmin=lo, vmax=hi)
    ax.set_title("(B) discontinuity image sqrt(I1'^2 + I2'^2)")
    ax = axes[1, 0]
    ax.imshow(comb, origin="lower", extent=ext, cmap="gray", vmin=lo, vmax=hi)
    S = np.ma.masked_less(analysis.score_map, 0.05)
    im = ax.imshow(S, origin="lower", extent=ext, cmap="inferno", vmin=0, vmax=1, alpha=0.8)
    fig.colorbar(im, ax=ax, label="S (classifier)", shrink=0.8)
    ax.set_title("(C) classifier score S")
    ax = axes[1, 1]
    ax.imshow(comb, origin="lower", extent=ext, cmap="gray", vmin=lo, vmax=hi)
    for wr in analysis.wrinkles:
        ok = wr.probability >= analysis.threshold
        ax.plot([wr.p0[0], wr.p1[0]], [wr.p0[1], wr.p1[1]], color="lime" if ok else "orange", lw=2.5 if ok else 1.2)
        mid = ((wr.p0[0] + wr.p1[0]) / 2, (wr.p0[1] + wr.p1[1]) / 2)
        ax.annotate(f"{wr.probability:.2f}", mid, color="lime" if ok else "orange", fontsize=8)
    for b in analysis.bumps:
        ax.add_patch(Ellipse(b.center, 4 * b.axes[0], 4 * b.axes[1], angle=math.degrees(b.angle), fill=False,
                             color="red", ls="--", lw=1))
    for a, b, clipped in analysis.cloth.edges():
        ax.plot([a[0], b[0]], [a[1], b[1]], color="cyan", lw=1.0, ls=":" if clipped else "-")
    state = "clear" if analysis.clear else "not clear"
    ax.set_title(f"(D) wrinkles P = Q R (green >= {analysis.threshold:.2f}); {state}")
    for a in axes.ravel():
        a.set_xlabel("x (m)")
        a.set_ylabel("y (m)")
        a.set_xlim(ext[0], ext[1])
        a.set_ylim(ext[2], ext[3])
    out = Path(path)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out
