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


def distance_figure(rows: list[dict], quantity: str, *, direction: str = "z", cases=None, title: str = ""):
    """An indicator against distance from the track centre, one line per case
    (thesis Figs. 7-1, 7-2, 7-27, 7-28, ...).

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`railvib.results.indicator_rows` (with ``case``).
    quantity : "ppv_m_s" | "kbfmax_m_s" | "vdb_db"
    direction : "x" | "y" | "z"
    cases : order of the cases (default: first appearance)
    """
    labels = {"ppv_m_s": ("PPV", "mm/s", 1e3), "kbfmax_m_s": ("KB$_{F,max}$", "mm/s", 1e3),
              "vdb_db": ("VdB", "dB", 1.0)}
    if quantity not in labels:
        raise ValueError(f"quantity must be one of {sorted(labels)}; got {quantity!r}")
    name, unit, fac = labels[quantity]
    sel = [r for r in rows if r["direction"] == direction]
    cases = cases or list(dict.fromkeys(r["case"] for r in sel))
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    markers = "osd^v<>p*h"
    for k, case in enumerate(cases):
        pts = sorted((r["distance_m"], r[quantity] * fac) for r in sel if r["case"] == case)
        if pts:
            x, y = zip(*pts)
            ax.plot(x, y, marker=markers[k % len(markers)], lw=1.2, label=case)
    comp = {"x": "lateral", "y": "longitudinal", "z": "vertical"}[direction]
    ax.set_xlabel("Distance from track centre (m)")
    ax.set_ylabel(f"{name}, {comp} ({unit})")
    if quantity != "vdb_db":
        ax.set_ylim(bottom=0.0)
    # the title is the study's free-text description: shown as written, never as mathtext
    ax.set_title((title or f"{name} against distance").replace("$", r"\$"))
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    return fig


def irf_figure(irf, t_s):
    """Rail point IRF at the middle rail node and receiver vertical-velocity IRFs for an
    impulse there (thesis Sec. 5.5)."""
    j = irf.rail_y_m.size // 2
    h = irf.rail_irf(t_s, [j], [j])[0, 0]
    g = irf.receiver_velocity_irf(t_s, [j])[:, 2, 0]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6.4, 6.0), sharex=True)
    a1.plot(t_s, h * 1e9, lw=1.0)
    a1.set_ylabel("rail displacement\n(nm per N s)")
    a1.set_title(f"IRFs for a unit impulse on the rail at y = {irf.rail_y_m[j]:.2f} m")
    for i in range(g.shape[0]):
        a2.plot(t_s, g[i] * 1e9, lw=0.8, label=f"x = {irf.receiver_xy_m[i, 0]:.1f} m")
    a2.set_xlabel("time (s)")
    a2.set_ylabel("vertical ground velocity\n(nm/s per N s)")
    a2.legend(fontsize=7, ncol=3)
    for a in (a1, a2):
        a.grid(alpha=0.3)
    return fig


def surface_response_figure(resp, reference=None):
    """Vertical surface velocity under the Ricker force at each receiver (offset by
    distance), the half-space reference dashed where given, and |H_zz| against frequency.

    Parameters
    ----------
    resp : railvib.surface.SurfaceResponse
    reference : ndarray (n_r, n_t), m/s, optional
    """
    fig, (ax_t, ax_f) = plt.subplots(1, 2, figsize=(11, 5))
    peak = np.abs(resp.ricker_velocity[:, 2]).max(axis=1)
    for k, r in enumerate(resp.distance_m):
        scale = 0.4 / peak[k] if peak[k] > 0 else 1.0
        ax_t.plot(resp.t_s, r + scale * resp.ricker_velocity[k, 2], color="C0", lw=1,
                  label="model" if k == 0 else None)
        if reference is not None:
            ax_t.plot(resp.t_s, r + scale * reference[k], color="C3", lw=1, ls="--",
                      label="half-space (Lamb)" if k == 0 else None)
        ax_f.semilogy(resp.freq_hz, np.abs(resp.receptance[k, 2]), lw=1, label=f"{r:.1f} m")
    ax_t.set_xlabel("time (s)")
    ax_t.set_ylabel("distance (m); vertical velocity, each trace scaled to its peak")
    ax_t.legend(loc="lower right")
    ax_f.set_xlabel("frequency (Hz)")
    ax_f.set_ylabel("|vertical receptance| (m/N)")
    ax_f.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return fig
