"""Figures of the thesis, drawn with matplotlib's Agg backend (no display needed).

Every figure is drawn in one style, :data:`STYLE` (matplotlib rcParams applied when
this module is imported): sizes, fonts, grid, line widths and the colour cycle are
set here only, never per figure. The figure functions take arrays and tables (no
stage files) and return the figure; :func:`save_figure` writes it as PNG and PDF and
:func:`write_table` its data as CSV beside it.
"""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

STYLE = {
    "figure.figsize": (6.4, 4.4),
    "figure.dpi": 100,
    "savefig.dpi": 150,
    "font.size": 9.0,
    "axes.titlesize": 9.0,
    "axes.labelsize": 9.0,
    "legend.fontsize": 8.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "axes.grid": True,
    "axes.grid.which": "both",
    "grid.alpha": 0.3,
    "lines.linewidth": 1.0,
    "lines.markersize": 5.0,
    "axes.prop_cycle": matplotlib.cycler(color=["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e",
                                                "#8c564b", "#17becf", "#7f7f7f"]),
    "legend.framealpha": 0.85,
    "text.usetex": False,
}
"""The one style of every railvib figure (matplotlib rcParams)."""
plt.rcParams.update(STYLE)

MEASURED_STYLE = dict(color="k", lw=0.8, ls="--")
"""How a measured record is drawn over the predictions (black dashed)."""
MARKERS = "osd^v<>p*h"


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
    fig_freq, ax = plt.subplots()
    for h in spacings:
        f = elastic[h]
        ax.plot(np.arange(1, f.size + 1), f, label=f"{h:g} m")
    ax.set_xlabel("Mode number")
    ax.set_ylabel("Natural frequency (Hz)")
    ax.set_title("Free-free layer: natural frequencies by mesh size")
    ax.legend(title="mesh (x, y)")

    fig_conv, ax2 = plt.subplots()
    ref = elastic[spacings[0]]
    for h in spacings[1:]:
        f = elastic[h]
        n = min(f.size, ref.size)
        ax2.plot(np.arange(1, n + 1), 100 * (f[:n] - ref[:n]) / ref[:n], label=f"{h:g} m")
    ax2.axhline(0, color="k", lw=0.6)
    ax2.set_xlabel("Mode number")
    ax2.set_ylabel(f"Deviation from the {spacings[0]:g} m mesh (%)")
    ax2.set_title("Convergence with mesh size")
    ax2.legend(title="mesh (x, y)")

    lines = ["spacing_m,mode,freq_hz"]
    for h in spacings:
        lines += [f"{h:g},{i + 1},{f:.6f}" for i, f in enumerate(elastic[h])]
    return fig_freq, fig_conv, "\n".join(lines) + "\n"


def distance_figure(rows: list[dict], quantity: str, *, direction: str = "z", cases=None, title: str = "",
                    labels: dict | None = None):
    """An indicator against distance from the track centre, one line per case
    (thesis Figs. 7-1, 7-2, 7-27, 7-28, ...).

    Parameters
    ----------
    rows : list of dict
        Rows of :func:`railvib.results.indicator_rows` (with ``case``).
    quantity : "ppv_m_s" | "kbfmax_m_s" | "vdb_db"
    direction : "x" | "y" | "z"
    cases : order of the cases (default: first appearance)
    labels : dict case -> legend label (default: the case names)
    """
    labels = {"ppv_m_s": ("PPV", "mm/s", 1e3), "kbfmax_m_s": ("KB$_{F,max}$", "mm/s", 1e3),
              "vdb_db": ("VdB", "dB", 1.0)}
    if quantity not in labels:
        raise ValueError(f"quantity must be one of {sorted(labels)}; got {quantity!r}")
    name, unit, fac = labels[quantity]
    sel = [r for r in rows if r["direction"] == direction]
    cases = cases or list(dict.fromkeys(r["case"] for r in sel))
    fig, ax = plt.subplots()
    markers = MARKERS
    for k, case in enumerate(cases):
        pts = sorted((r["distance_m"], r[quantity] * fac) for r in sel if r["case"] == case)
        if pts:
            x, y = zip(*pts)
            ax.plot(x, y, marker=markers[k % len(markers)], label=(labels or {}).get(case, case))
    comp = {"x": "lateral", "y": "longitudinal", "z": "vertical"}[direction]
    ax.set_xlabel("Distance from track centre (m)")
    ax.set_ylabel(f"{name}, {comp} ({unit})")
    if quantity != "vdb_db":
        ax.set_ylim(bottom=0.0)
    # the title is the study's free-text description: shown as written, never as mathtext
    ax.set_title((title or f"{name} against distance").replace("$", r"\$"))
    ax.legend()
    return fig


def irf_figure(irf, t_s):
    """Rail point IRF at the middle rail node and receiver vertical-velocity IRFs for an
    impulse there (thesis Sec. 5.5)."""
    j = irf.rail_y_m.size // 2
    h = irf.rail_irf(t_s, [j], [j])[0, 0]
    g = irf.receiver_velocity_irf(t_s, [j])[:, 2, 0]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6.4, 6.0), sharex=True)
    a1.plot(t_s, h * 1e9)
    a1.set_ylabel("rail displacement\n(nm per N s)")
    a1.set_title(f"IRFs for a unit impulse on the rail at y = {irf.rail_y_m[j]:.2f} m")
    for i in range(g.shape[0]):
        a2.plot(t_s, g[i] * 1e9, lw=0.8, label=f"x = {irf.receiver_xy_m[i, 0]:.1f} m")
    a2.set_xlabel("time (s)")
    a2.set_ylabel("vertical ground velocity\n(nm/s per N s)")
    a2.legend(fontsize=7, ncol=3)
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


# ------------------------------------------------------------------ figures of issue 21 (data in, figure out)
def write_table(path, header, rows) -> str:
    """CSV text of a figure's data (``header`` names with units, one list per row; floats
    with 6 significant digits, as :func:`railvib.results.write_rows`), written atomically
    to ``path`` if given."""
    from railvib.results import write_rows

    return write_rows([dict(zip(header, r)) for r in rows], path, columns=tuple(header))


def _title(fig_or_ax, title: str, thesis: str | None):
    text = f"Figure {thesis}: {title}" if thesis else title
    text = text.replace("$", r"\$")  # free text, never mathtext
    if hasattr(fig_or_ax, "suptitle"):
        fig_or_ax.suptitle(text)
    else:
        fig_or_ax.set_title(text)


_COMPONENT = {"x": "horizontal", "y": "longitudinal", "z": "vertical"}


def history_figure(t_s, traces: dict, directions, *, ylabel: str, title: str = "", thesis: str | None = None,
                   measured: dict | None = None, scale: float = 1e3):
    """Time histories at one receiver, one panel per direction, one line per case
    (thesis Figs. 6-2, 6-3, 6-12 ... 6-15).

    Parameters
    ----------
    t_s : ndarray (n_t,), s
    traces : dict label -> ndarray (n_dir, n_t), m/s
        One entry per case, components in the order of ``directions``.
    directions : sequence of "x" | "y" | "z", (n_dir,)
    ylabel : str
        Quantity and unit after scaling, e.g. "velocity (mm/s)".
    measured : dict direction -> (t_s (n_m,), values (n_m,)) in m/s, optional
        A measured record, drawn black dashed on its own time axis.
    scale : float
        Factor from m/s to the plotted unit (1e3: mm/s).

    Returns
    -------
    Figure
    """
    directions = list(directions)
    fig, axes = plt.subplots(len(directions), 1, figsize=(6.4, 1.2 + 2.0 * len(directions)), sharex=True,
                             squeeze=False)
    for k, d in enumerate(directions):
        ax = axes[k, 0]
        for label, v in traces.items():
            ax.plot(t_s, scale * np.asarray(v)[k], label=label)
        if measured and d in measured:
            tm, vm = measured[d]
            ax.plot(tm, scale * np.asarray(vm), label="measured", **MEASURED_STYLE)
        ax.set_ylabel(f"{_COMPONENT[d]} {ylabel}")
        ax.legend(loc="upper right")
    axes[-1, 0].set_xlabel("time (s)")
    _title(fig if len(directions) > 1 else axes[0, 0], title, thesis)
    fig.tight_layout()
    return fig


def spectrum_figure(freq_hz, amplitude: dict, band_hz, band_level_db: dict, directions, *, title: str = "",
                    thesis: str | None = None, band_limit_hz: float | None = None, measured_amplitude=None,
                    measured_levels=None, f_max_hz: float = 100.0, v_ref_m_s: float | None = None):
    """Frequency content at one receiver: narrow-band amplitude spectrum (left) and
    one-third-octave velocity levels (right), one row per direction, one line per case
    (thesis Figs. 6-4, 6-5, 6-16, 6-17, 7-16).

    Parameters
    ----------
    freq_hz : ndarray (n_f,), Hz
    amplitude : dict label -> ndarray (n_dir, n_f), m/s/Hz
        One-sided Fourier amplitude |V(f)| of each case.
    band_hz : ndarray (n_b,), Hz
        Nominal one-third-octave centres.
    band_level_db : dict label -> ndarray (n_dir, n_b), dB re v_ref
    directions : sequence of "x" | "y" | "z", (n_dir,)
    band_limit_hz : float, optional
        Upper limit of the model's resolved band, drawn as a dotted line.
    measured_amplitude : dict direction -> (freq_hz, |V| m/s/Hz), optional
    measured_levels : dict direction -> (band_hz, dB), optional
    f_max_hz : upper limit of the narrow-band axis, Hz
    v_ref_m_s : reference velocity of the levels (named on the axis), m/s
    """
    directions = list(directions)
    fig, axes = plt.subplots(len(directions), 2, figsize=(9.6, 1.4 + 2.4 * len(directions)), squeeze=False)
    for k, d in enumerate(directions):
        a_nb, a_3 = axes[k]
        for label, amp in amplitude.items():
            a_nb.plot(freq_hz, 1e3 * np.asarray(amp)[k], label=label)
        for j, (label, lev) in enumerate(band_level_db.items()):
            a_3.plot(band_hz, np.asarray(lev)[k], marker=MARKERS[j % len(MARKERS)], label=label)
        if measured_amplitude and d in measured_amplitude:
            f, a = measured_amplitude[d]
            a_nb.plot(f, 1e3 * np.asarray(a), label="measured", **MEASURED_STYLE)
        if measured_levels and d in measured_levels:
            f, lev = measured_levels[d]
            a_3.plot(f, lev, marker="x", label="measured", **MEASURED_STYLE)
        for ax, loc in ((a_nb, "upper right"), (a_3, "lower center")):
            if band_limit_hz:
                ax.axvline(band_limit_hz, color="0.4", ls=":", lw=0.8, label=f"model band {band_limit_hz:g} Hz")
            ax.legend(loc=loc)
        a_nb.set_xlim(0.0, f_max_hz)
        a_nb.set_ylabel(f"{_COMPONENT[d]} |V(f)| (mm/s/Hz)")
        a_3.set_xscale("log")
        top = max((np.max(np.asarray(lev)[k][np.isfinite(np.asarray(lev)[k])], initial=-np.inf)
                   for lev in band_level_db.values()), default=-np.inf)
        if np.isfinite(top):
            a_3.set_ylim(top - 80.0, top + 5.0)  # 80 dB below the highest band
        a_3.set_ylabel(f"{_COMPONENT[d]} level (dB" + (f" re {v_ref_m_s:g} m/s)" if v_ref_m_s else ")"))
    axes[-1, 0].set_xlabel("frequency (Hz)")
    axes[-1, 1].set_xlabel("one-third-octave band centre (Hz)")
    _title(fig, title, thesis)
    fig.tight_layout()
    return fig


def levels_figure(series: dict, *, ylabel: str, title: str = "", thesis: str | None = None,
                  measured=None, difference_db=None, zero_floor: bool = True):
    """An indicator against distance from the track centre, one line per case, the
    measured levels as black crosses and their difference in dB written beside them
    (thesis Figs. 6-6 ... 6-11, 6-18, 6-19, 7-9, 7-10).

    Parameters
    ----------
    series : dict label -> (distance_m (n,), value (n,))
        Values already in the plotted unit.
    ylabel : str
        Quantity and unit.
    measured : (distance_m (n_m,), value (n_m,)), optional
    difference_db : (n_m,) dB, optional
        Prediction minus measurement at each measured distance.
    zero_floor : bool
        Start the y axis at 0 (velocities; not levels in dB).
    """
    fig, ax = plt.subplots()
    for k, (label, (x, y)) in enumerate(series.items()):
        ax.plot(x, y, marker=MARKERS[k % len(MARKERS)], label=label)
    if measured is not None and len(measured[0]):
        xm, ym = measured
        ax.plot(xm, ym, "x", color="k", ms=7, mew=1.5, label="measured")
        if difference_db is not None:
            for x, y, dd in zip(xm, ym, difference_db):
                ax.annotate(f"{dd:+.1f} dB", (x, y), textcoords="offset points", xytext=(4, 6), fontsize=7)
    ax.set_xlabel("Distance from track centre (m)")
    ax.set_ylabel(ylabel)
    if zero_floor:
        ax.set_ylim(bottom=0.0)
    _title(ax, title, thesis)
    ax.legend()
    return fig


def profiles_figure(y_m, profiles: dict, *, title: str = "", thesis: str | None = None):
    """Rail profiles r(y) of several unevenness classes (thesis Fig. 7-13).

    Parameters
    ----------
    y_m : ndarray (n_y,), m along the track
    profiles : dict label -> ndarray (n_y,), m (positive downwards)
    """
    fig, ax = plt.subplots(figsize=(8.0, 3.6))
    for label, r in profiles.items():
        ax.plot(y_m, 1e3 * np.asarray(r), label=label)
    ax.set_xlabel("y along the track (m)")
    ax.set_ylabel("rail unevenness r (mm, positive down)")
    _title(ax, title, thesis)
    ax.legend()
    return fig
