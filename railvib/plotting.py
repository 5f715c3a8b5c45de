"""Figures of the thesis, drawn with matplotlib's Agg backend (no display needed)."""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def save_figure(fig, *paths) -> None:
    """Save one figure to each path (PNG at 150 dpi, PDF vector), atomically."""
    for path in paths:
        root, ext = os.path.splitext(path)
        tmp = f"{root}.tmp{ext}"
        fig.savefig(tmp, dpi=150, bbox_inches="tight")
        os.replace(tmp, path)
    plt.close(fig)


def mesh_study_figures(sets: dict):
    """Figures 4-5 and 4-6 (Sec. 4.6) from the layer ModalSets of each mesh size.

    Parameters
    ----------
    sets : dict float -> ModalSet
        In-plane spacing in m -> the layer's free-free modes.

    Returns
    -------
    fig_freq : Figure
        Natural frequency (Hz) against mode number for each mesh (elastic modes).
    fig_conv : Figure
        Relative deviation of each mesh's frequencies from the finest mesh's, against
        mode number.
    table : str
        CSV text: spacing_m, mode, freq_hz (elastic modes numbered from 1).
    """
    spacings = sorted(sets)
    elastic = {h: sets[h].freq_hz[sets[h].freq_hz > 0] for h in spacings}
    fig_freq, ax = plt.subplots(figsize=(6.4, 4.4))
    for h in spacings:
        f = elastic[h]
        ax.plot(np.arange(1, f.size + 1), f, label=f"{h:g} m", lw=1.2)
    ax.set_xlabel("Mode number")
    ax.set_ylabel("Natural frequency (Hz)")
    ax.set_title("Free-free layer: natural frequencies by mesh size")
    ax.grid(alpha=0.3)
    ax.legend(title="mesh (x, y)")

    fig_conv, ax2 = plt.subplots(figsize=(6.4, 4.4))
    ref = elastic[spacings[0]]
    for h in spacings[1:]:
        f = elastic[h]
        n = min(f.size, ref.size)
        ax2.plot(np.arange(1, n + 1), 100 * (f[:n] - ref[:n]) / ref[:n], label=f"{h:g} m", lw=1.2)
    ax2.axhline(0, color="k", lw=0.6)
    ax2.set_xlabel("Mode number")
    ax2.set_ylabel(f"Deviation from the {spacings[0]:g} m mesh (%)")
    ax2.set_title("Convergence with mesh size")
    ax2.grid(alpha=0.3)
    ax2.legend(title="mesh (x, y)")

    lines = ["spacing_m,mode,freq_hz"]
    for h in spacings:
        lines += [f"{h:g},{i + 1},{f:.6f}" for i, f in enumerate(elastic[h])]
    return fig_freq, fig_conv, "\n".join(lines) + "\n"
