"""The data of the thesis' figures (time histories, KB_F(t), spectra, levels against
distance, per axle load, rail profiles) and the measured records of the validation
sites that they are compared with (Ch. 6).

The figures themselves are drawn by :mod:`railvib.plotting`; :func:`make_figure`
turns one entry of :func:`railvib.figlist.study_figures` plus arrays and tables
into a figure and its data table, so every figure can be made without Snakemake.

Measured records (config ``validation.<site>.measured``)
--------------------------------------------------------
The sites' measurements are not public; a user who has them gives CSV files, one of
two layouts, told apart by the first header field:

* **time history**: ``time_s`` then one column per receiver and direction named
  ``<direction>_<distance>m_m_s`` (direction ``x`` horizontal, ``y`` longitudinal,
  ``z`` vertical; distance from the track centre in m), velocity in m/s, e.g.::

      time_s,z_9m_m_s,z_11m_m_s,x_9m_m_s
      0.0000,1.2e-05,3.1e-06,2.0e-06

  The levels of the record (PPV, KB_F,max, VdB, r.m.s.) are computed with the same
  settings (config ``indicators``) as the predictions'.
* **levels**: ``distance_m,direction`` then any of ``ppv_m_s``, ``kbfmax_m_s``,
  ``vdb_db``, ``rms_m_s`` (an empty cell: not measured), e.g.::

      distance_m,direction,ppv_m_s,vdb_db
      7,z,0.00081,88.2

A level given in a levels file takes precedence over one computed from a time record.
The difference table (:func:`difference_rows`) gives prediction minus measurement in
dB at each measured distance: ``20 log10(predicted / measured)`` for velocities,
``predicted - measured`` for VdB.
"""

from __future__ import annotations

import csv
import math
import re

import numpy as np

from railvib import indicators
from railvib.figlist import MeasuredError, measured_files

__all__ = ["MeasuredRecord", "amplitude_spectrum", "band_levels", "difference_rows", "kbf_history",
           "lowpassed", "make_figure", "measured_files", "read_measured", "record_levels", "rms_from_vdb"]

_TIME_COLUMN = re.compile(r"^([xyz])_([0-9]+(?:\.[0-9]+)?)m_m_s$")
LEVEL_COLUMNS = ("ppv_m_s", "kbfmax_m_s", "vdb_db", "rms_m_s")


# ------------------------------------------------------------------ signal processing
def lowpassed(v, fs_hz: float, settings: dict) -> np.ndarray:
    """The velocity low-pass filtered as the indicators are (Sec. 5.6; config
    ``indicators.kb_f`` lowpass_order, lowpass_hz); shape of ``v`` (..., n_t), m/s."""
    from railvib.results import _lowpass

    kb = settings["kb_f"]
    return _lowpass(np.asarray(v, float), fs_hz, kb.get("lowpass_order", 4), kb.get("lowpass_hz"))


def amplitude_spectrum(v, fs_hz: float):
    """One-sided Fourier amplitude |V(f)| = |dt sum_n v_n exp(-2 pi i f t_n)| of a record.

    Parameters
    ----------
    v : ndarray (..., n_t), m/s
    fs_hz : float, Hz

    Returns
    -------
    freq_hz : ndarray (n_t // 2 + 1,), Hz
    amplitude : ndarray (..., n_f), m/s/Hz (= m)
        Parseval: ``sum(w |V|^2) df = sum(v^2) dt`` with ``w = 2`` except at 0 and Nyquist.
    """
    v = np.asarray(v, float)
    n = v.shape[-1]
    return np.fft.rfftfreq(n, 1.0 / fs_hz), np.abs(np.fft.rfft(v, axis=-1)) / fs_hz


def kbf_history(v, fs_hz: float, settings: dict) -> np.ndarray:
    """KB_F(t) (DIN 4150-2, config ``indicators.kb_f``) of the low-passed velocity, as
    the KB_F,max of the indicator tables; shape of ``v`` (..., n_t), m/s."""
    kb = settings["kb_f"]
    return indicators.kb_f(lowpassed(v, fs_hz, settings), fs_hz, tau_s=kb["tau_s"], f0_hz=kb["highpass_f0_hz"])


def band_levels(v, fs_hz: float, settings: dict):
    """One-third-octave velocity levels (config ``indicators.vdb``: band range, v_ref).

    Returns
    -------
    nominal_hz : ndarray (n_b,), Hz
    level_db : ndarray (..., n_b), dB re v_ref (-inf: an empty band)
    """
    vd = settings["vdb"]
    f_hi = float(vd.get("third_octave_max_hz", 80.0))
    while f_hi * 10 ** (1 / 20) >= fs_hz / 2:  # the top band must lie below Nyquist
        f_hi /= 10 ** 0.1
    out = indicators.third_octave_levels(v, fs_hz, f_min_hz=float(vd.get("third_octave_min_hz", 1.0)), f_max_hz=f_hi,
                                         v_ref=vd["v_ref_m_s"])
    return out.nominal_hz, out.level_db


def rms_from_vdb(vdb_db, v_ref_m_s: float):
    """Maximum running r.m.s. velocity (m/s) of a VdB level: v_ref 10^(L/20)."""
    return v_ref_m_s * 10.0 ** (np.asarray(vdb_db, float) / 20.0)


def record_levels(v, fs_hz: float, settings: dict) -> dict:
    """PPV, KB_F,max, VdB and r.m.s. of one velocity record (m/s), as the indicator
    tables compute them (:func:`railvib.results.indicator_rows`)."""
    from railvib.results import indicator_rows

    v = np.asarray(v, float)
    row = indicator_rows(np.broadcast_to(v, (1, 3, v.size)), fs_hz, [0.0], settings)[2]
    return {"ppv_m_s": row["ppv_m_s"], "kbfmax_m_s": row["kbfmax_m_s"], "vdb_db": row["vdb_db"],
            "rms_m_s": float(rms_from_vdb(row["vdb_db"], settings["vdb"]["v_ref_m_s"]))}


# ------------------------------------------------------------------ measured records
class MeasuredRecord:
    """A site's measured data (module docstring).

    Attributes
    ----------
    time_s : dict (distance_m, direction) -> ndarray (n_t,), s
    velocity_m_s : dict (distance_m, direction) -> ndarray (n_t,), m/s
    levels : dict (distance_m, direction) -> dict quantity -> value (m/s or dB)
        Given levels, and levels computed from the time records where none is given.
    """

    def __init__(self):
        self.time_s, self.velocity_m_s, self.levels = {}, {}, {}

    def trace(self, distance_m: float, direction: str):
        """``(time_s, velocity_m_s)`` at ``distance_m`` in ``direction``, or None if not held."""
        key = (float(distance_m), direction)
        return (self.time_s[key], self.velocity_m_s[key]) if key in self.velocity_m_s else None


def _float(text, path, lineno, column):
    try:
        x = float(text)
    except ValueError:
        x = math.nan
    if not math.isfinite(x):
        raise MeasuredError(f"{path}, line {lineno}: {column} = {text!r} is not a finite number")
    return x


def read_measured(paths, settings: dict) -> MeasuredRecord:
    """Read a site's measured CSV files (module docstring) into one record.

    Parameters
    ----------
    paths : sequence of path
    settings : the config ``indicators`` section (for the levels of time records)

    Raises
    ------
    MeasuredError
        Naming the file, the line or column and the layouts it may have.
    """
    rec = MeasuredRecord()
    given = {}
    layouts = ("time_s,<direction>_<distance>m_m_s,...  or  distance_m,direction,"
               "[ppv_m_s],[kbfmax_m_s],[vdb_db],[rms_m_s]")
    for path in paths:
        with open(path, newline="") as fh:
            rows = list(csv.reader(fh))
        if not rows:
            raise MeasuredError(f"{path}: empty; expected a header {layouts}")
        header, body = [h.strip() for h in rows[0]], rows[1:]
        if header[0] == "time_s":
            cols = []
            for name in header[1:]:
                m = _TIME_COLUMN.match(name)
                if not m:
                    raise MeasuredError(f"{path}: column {name!r} is not <direction>_<distance>m_m_s "
                                        f"(e.g. z_9m_m_s, velocity in m/s)")
                cols.append((float(m.group(2)), m.group(1)))
            data = np.array([[_float(x, path, i + 2, header[j]) for j, x in enumerate(r)]
                             for i, r in enumerate(body) if r], float)
            if data.ndim != 2 or data.shape[0] < 2 or data.shape[1] != len(header):
                raise MeasuredError(f"{path}: expected at least 2 rows of {len(header)} numbers")
            t = data[:, 0]
            dt = np.diff(t)
            if not (np.all(dt > 0) and np.allclose(dt, dt[0], rtol=1e-6, atol=0)):
                raise MeasuredError(f"{path}: time_s must increase in equal steps (uniform sampling)")
            for j, key in enumerate(cols, start=1):
                rec.time_s[key], rec.velocity_m_s[key] = t, data[:, j]
                rec.levels.setdefault(key, {}).update(record_levels(data[:, j], 1.0 / dt[0], settings))
        elif header[:2] == ["distance_m", "direction"]:
            extra = [h for h in header[2:] if h not in LEVEL_COLUMNS]
            if extra:
                raise MeasuredError(f"{path}: unknown level columns {extra}; expected any of {list(LEVEL_COLUMNS)}")
            for i, r in enumerate(body, start=2):
                if not r:
                    continue
                if len(r) != len(header):
                    raise MeasuredError(f"{path}, line {i}: {len(r)} fields, expected {len(header)}")
                if r[1].strip() not in ("x", "y", "z"):
                    raise MeasuredError(f"{path}, line {i}: direction {r[1]!r}, expected x, y or z")
                key = (_float(r[0], path, i, "distance_m"), r[1].strip())
                for name, text in zip(header[2:], r[2:]):
                    if text.strip():
                        given.setdefault(key, {})[name] = _float(text, path, i, name)
        else:
            raise MeasuredError(f"{path}: header {header} is not a measured record's: expected {layouts}")
    for key, vals in given.items():
        rec.levels.setdefault(key, {}).update(vals)
    return rec


def difference_rows(predicted: dict, record: MeasuredRecord, quantities=LEVEL_COLUMNS, directions=None) -> list:
    """Prediction against measurement at every measured distance.

    Parameters
    ----------
    predicted : dict (distance_m, direction) -> dict quantity -> value
    record : MeasuredRecord
    quantities, directions : which to compare (default all)

    Returns
    -------
    list of dict
        ``distance_m, direction, quantity, predicted, measured, difference_db``:
        ``20 log10(predicted / measured)`` for velocities (m/s), the level difference
        for ``vdb_db``.
    """
    out = []
    for key in sorted(record.levels):
        d, direction = key
        if directions is not None and direction not in directions:
            continue
        pred = predicted.get(key)
        if pred is None:
            continue
        for q in quantities:
            if q in record.levels[key] and q in pred:
                p, m = float(pred[q]), float(record.levels[key][q])
                if q == "vdb_db":
                    diff = p - m
                else:
                    diff = 20.0 * math.log10(p / m) if p > 0 and m > 0 else math.nan
                out.append(dict(distance_m=d, direction=direction, quantity=q, predicted=p, measured=m,
                                difference_db=diff))
    return out


def predicted_levels(rows, case: str, v_ref_m_s: float) -> dict:
    """(distance_m, direction) -> levels of one case of a study table (with ``rms_m_s``)."""
    out = {}
    for r in rows:
        if r["case"] == case:
            out[(float(r["distance_m"]), r["direction"])] = {
                "ppv_m_s": r["ppv_m_s"], "kbfmax_m_s": r["kbfmax_m_s"], "vdb_db": r["vdb_db"],
                "rms_m_s": float(rms_from_vdb(r["vdb_db"], v_ref_m_s))}
    return out


# ------------------------------------------------------------------ one figure from its catalogue entry
_UNITS = {"ppv_m_s": ("PPV", "mm/s", 1e3), "kbfmax_m_s": ("KB$_{F,max}$", "mm/s", 1e3),
          "vdb_db": ("velocity level", "VdB", 1.0), "rms_m_s": ("r.m.s. velocity", "mm/s", 1e3)}
_COMPONENT = {"x": "horizontal", "y": "longitudinal", "z": "vertical"}


def _receiver(distances_m, d) -> int:
    for i, x in enumerate(distances_m):
        if abs(float(x) - float(d)) < 1e-9:
            return i
    raise ValueError(f"detail receiver {d} m is not one of the receivers' distances_m {list(distances_m)}; add "
                     "it to receivers.distances_m")


def make_figure(fig: dict, *, labels: dict, settings: dict, distances_m=(), responses=None, rows=None,
                measured: MeasuredRecord | None = None, axle_loads_n=None, profiles=None,
                band_limit_hz: float | None = None):
    """Draw one figure of the catalogue (:func:`railvib.figlist.study_figures`).

    Parameters
    ----------
    fig : dict
        The catalogue entry (kind, title, thesis, distance_m, directions, quantity).
    labels : dict case -> legend label, in legend order
    settings : the config ``indicators`` section
    distances_m : (n_receivers,) m, the receivers of the responses
    responses : dict case -> (t_s (n_t,), velocity (n_receivers, 3, n_t) m/s)
        For the kinds history, kbf_history and spectrum.
    rows : list of dict, a study table (:func:`railvib.results.read_rows`), for distance kinds
    measured : MeasuredRecord, optional
    axle_loads_n : dict case -> average axle load (N), for kind ``axle_load``
    profiles : (y_m (n_y,), dict case -> r (n_y,) m), for kind ``profiles``
    band_limit_hz : the model's resolved band, marked on spectra

    Returns
    -------
    figure : matplotlib Figure
    header : list of str
        Columns of the figure's data table (units in the names).
    table : list of list
        Its rows (the plotted data; measured values and differences included).
    diff : list of dict
        :func:`difference_rows` of the figure (empty without a measured record).
    """
    from railvib import plotting

    kind, dirs = fig["kind"], list(fig["directions"])
    idx = ["xyz".index(d) for d in dirs]
    title, thesis = fig["title"], fig.get("thesis")
    header, table, diff = [], [], []
    if kind in ("history", "kbf_history", "spectrum"):
        i = _receiver(distances_m, fig["distance_m"])
        d = float(fig["distance_m"])
        raw = {}  # label -> (t_s, fs_hz, velocity (n_dir, n_t) m/s) at the receiver
        for case, label in labels.items():
            t, v = responses[case]
            raw[label] = (np.asarray(t), 1.0 / float(t[1] - t[0]), np.asarray(v)[i][idx])
        meas = {}
        if measured is not None:
            for dd in dirs:
                tr = measured.trace(d, dd)
                if tr is not None:
                    meas[dd] = (tr[0], 1.0 / float(tr[0][1] - tr[0][0]), tr[1])
        if kind == "kbf_history":
            shown, ylabel, qname = kbf_history, "KB$_F$(t) (mm/s)", "kbf_m_s"
        else:
            shown, ylabel, qname = lowpassed, "velocity (mm/s)", "velocity_m_s"
        traces = {lb: (t, fs, shown(v, fs, settings)) for lb, (t, fs, v) in raw.items()}
        meas_shown = {dd: (t, shown(v, fs, settings)) for dd, (t, fs, v) in meas.items()}
        if kind in ("history", "kbf_history"):
            meas = meas_shown
            t0 = next(iter(traces.values()))[0]
            figure = plotting.history_figure(t0, {lb: v for lb, (t, fs, v) in traces.items()}, dirs, ylabel=ylabel,
                                             title=title, thesis=thesis, measured=meas)
            header = ["series", "direction", "time_s", qname]
            for lb, (t, fs, v) in traces.items():
                for k, dd in enumerate(dirs):
                    table += [[lb, dd, float(tt), float(x)] for tt, x in zip(t, v[k])]
            for dd, (tm, vm) in meas.items():
                table += [["measured", dd, float(tt), float(x)] for tt, x in zip(tm, vm)]
        else:
            amps, bands = {}, {}
            freq = nominal = None
            for lb, (t, fs, v) in traces.items():
                freq, amps[lb] = amplitude_spectrum(v, fs)
                nominal, bands[lb] = band_levels(v, fs, settings)
            m_amp, m_lev = {}, {}
            for dd, (tm, vm) in meas_shown.items():
                fs_m = 1.0 / float(tm[1] - tm[0])
                m_amp[dd] = amplitude_spectrum(vm, fs_m)
                m_lev[dd] = band_levels(vm, fs_m, settings)
            figure = plotting.spectrum_figure(freq, amps, nominal, bands, dirs, title=title, thesis=thesis,
                                              band_limit_hz=band_limit_hz, measured_amplitude=m_amp,
                                              measured_levels=m_lev, v_ref_m_s=settings["vdb"]["v_ref_m_s"])
            header = ["series", "direction", "kind", "freq_hz", "value"]
            for lb in amps:
                for k, dd in enumerate(dirs):
                    table += [[lb, dd, "amplitude_m_s_per_hz", float(f), float(a)] for f, a in zip(freq, amps[lb][k])]
                    table += [[lb, dd, "third_octave_db", float(f), float(a)] for f, a in zip(nominal, bands[lb][k])]
            for dd in m_amp:
                table += [["measured", dd, "amplitude_m_s_per_hz", float(f), float(a)] for f, a in zip(*m_amp[dd])]
                table += [["measured", dd, "third_octave_db", float(f), float(a)] for f, a in zip(*m_lev[dd])]
        if measured is not None:
            t, fs, v = next(iter(raw.values()))
            pred = {(d, dd): record_levels(v[k], fs, settings) for k, dd in enumerate(dirs)}
            diff = difference_rows(pred, measured, directions=dirs)
        return figure, header, table, diff
    if kind in ("distance", "axle_load"):
        q = fig["quantity"]
        direction = dirs[0]
        name, unit, fac = _UNITS[q]
        v_ref = settings["vdb"]["v_ref_m_s"]
        series = {}
        header = ["series", "direction", "distance_m", f"{q}" if kind == "distance" else f"{q}_per_100kn"]
        for case, label in labels.items():
            pred = predicted_levels(rows, case, v_ref)
            ds = sorted(dd for (dd, di) in pred if di == direction)
            vals = np.array([pred[(dd, direction)][q] for dd in ds])
            if kind == "axle_load":
                vals = vals / (axle_loads_n[case] / 1e5)
            series[label] = (np.array(ds), fac * vals)
            table += [[label, direction, dd, float(x)] for dd, x in zip(ds, vals)]
        m_xy, m_diff = None, None
        if measured is not None:
            case = next(iter(labels))
            diff = difference_rows(predicted_levels(rows, case, v_ref), measured, quantities=(q,),
                                   directions=[direction])
            if diff:
                m_xy = (np.array([r["distance_m"] for r in diff]), fac * np.array([r["measured"] for r in diff]))
                m_diff = [r["difference_db"] for r in diff]
                header += ["difference_db"]
                table = [r + [""] for r in table]
                table += [["measured", direction, r["distance_m"], r["measured"], r["difference_db"]] for r in diff]
        if kind == "axle_load":
            ylabel = f"{name} per 100 kN average axle load, {_COMPONENT[direction]} ({unit})"
        else:
            ylabel = f"{name}, {_COMPONENT[direction]} ({unit})"
        figure = plotting.levels_figure(series, ylabel=ylabel, title=title, thesis=thesis, measured=m_xy,
                                        difference_db=m_diff, zero_floor=q != "vdb_db")
        return figure, header, table, diff
    if kind == "profiles":
        y, prof = profiles
        figure = plotting.profiles_figure(y, {labels[c]: r for c, r in prof.items()}, title=title, thesis=thesis)
        header = ["series", "y_m", "unevenness_m"]
        for c, r in prof.items():
            table += [[labels[c], float(yy), float(x)] for yy, x in zip(y, r)]
        return figure, header, table, diff
    raise ValueError(f"unknown figure kind {kind!r} (railvib.figlist)")
