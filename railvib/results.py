"""Indicator tables of train passages (thesis Sec. 2.5, Ch. 7): one row per receiver and direction.

Columns (SI units in the names): ``distance_m`` (the configured receiver distance from
the track centre; the ground DOF used is the nearest surface DOF of each component, the
FD grid being staggered: its x is in the response file's ``receiver_xy_m``), ``direction``
(x lateral, y along the track, z vertical), ``ppv_m_s``
(peak particle velocity), ``kbfmax_m_s`` (DIN 4150-2 KB_F,max, the maximum of the
running RMS of the KB-weighted velocity, tau 0.125 s), ``vdb_db`` (velocity level re
the configured v_ref, maximum running RMS over averaging_s). Velocities are low-pass
filtered first as the thesis does (Sec. 5.6: 4th-order Butterworth; cut-off from config).
"""

from __future__ import annotations

import csv
import io
import math

import numpy as np

from railvib import indicators

__all__ = ["COLUMNS", "HEALTH_COLUMNS", "STUDY_COLUMNS", "indicator_rows", "response_health", "study_rows",
           "write_rows", "read_rows", "TableError"]

COLUMNS = ("case", "distance_m", "direction", "ppv_m_s", "kbfmax_m_s", "vdb_db")
HEALTH_COLUMNS = ("contact_loss_flag", "contact_loss_fraction", "peak_to_static")
"""Response health figures a study table repeats on every row of a case
(:func:`railvib.response.check_health`): the flag of a confirmed contact-loss case (0 or
1), the fraction of wheel samples without contact and the largest contact force over
the static wheel load."""
STUDY_COLUMNS = COLUMNS + HEALTH_COLUMNS
"""Columns of ``results/studies/<study>/indicators.csv``."""
DIRECTIONS = ("x", "y", "z")


def _lowpass(v: np.ndarray, sampling_rate_hz: float, order: int, f_hz: float) -> np.ndarray:
    from scipy import signal

    if f_hz is None or f_hz >= 0.5 * sampling_rate_hz:
        return v
    sos = signal.butter(int(order), float(f_hz), btype="low", fs=sampling_rate_hz, output="sos")
    return signal.sosfilt(sos, v, axis=-1)


def indicator_rows(velocity_m_s: np.ndarray, sampling_rate_hz: float, distances_m, settings: dict,
                   case: str = "") -> list[dict]:
    """Indicator rows of one passage.

    Parameters
    ----------
    velocity_m_s : (n_receivers, 3, n_t) m/s
    sampling_rate_hz : sampling rate, Hz
    distances_m : (n_receivers,) m
    settings : the config ``indicators`` section (kb_f: highpass_f0_hz, tau_s,
        lowpass_order, lowpass_hz; vdb: v_ref_m_s, averaging_s)
    case : case label written in the ``case`` column
    """
    v = np.asarray(velocity_m_s, float)
    if v.ndim != 3 or v.shape[1] != 3:
        raise ValueError(f"velocity_m_s must have shape (n_receivers, 3, n_t); got {v.shape}")
    kb, vd = settings["kb_f"], settings["vdb"]
    v = _lowpass(v, sampling_rate_hz, kb.get("lowpass_order", 4), kb.get("lowpass_hz"))
    rows = []
    for i, d in enumerate(distances_m):
        for c, name in enumerate(DIRECTIONS):
            s = v[i, c]
            rows.append({"case": case, "distance_m": float(d), "direction": name, "ppv_m_s": float(indicators.ppv(s)),
                         "kbfmax_m_s": float(indicators.kb_f_max(s, sampling_rate_hz, tau_s=kb["tau_s"],
                                                                 f0_hz=kb["highpass_f0_hz"])),
                         "vdb_db": float(indicators.vdb(s, sampling_rate_hz, v_ref=vd["v_ref_m_s"],
                                                        averaging_s=vd["averaging_s"]))})
    return rows


def response_health(path) -> dict:
    """The health figures of a response stage file (``results/response/<run>.h5``).

    Returns
    -------
    dict
        ``Response.attrs["health"]`` as written by the response rule, including
        ``contact_loss_flag`` of :func:`railvib.response.check_health`.

    Raises
    ------
    ValueError
        If the file holds no health figures or no ``contact_loss_flag`` (not gated).
    """
    from railvib import h5io

    with h5io.open_stage(path, "Response") as h5:
        health = h5io.read_json_attr(h5, "health")
    missing = [k for k in ("contact_loss_flag",) + HEALTH_COLUMNS[1:] if k not in health]
    if missing:
        raise ValueError(f"response file {path} lacks the health figures {missing} (written by the response "
                         f"rule's gate, railvib.response.check_health); rerun the response")
    return health


def study_rows(cases, indicator_paths, response_paths, rows_per_case: int | None = None) -> list[dict]:
    """Rows of a study table: each case's indicator rows with its response health.

    Parameters
    ----------
    cases : sequence of str, (n_cases,)
        Case labels, in table order.
    indicator_paths, response_paths : sequence of path, (n_cases,)
        Each case's ``<run>_indicators.csv`` and ``<run>.h5``.
    rows_per_case : int, optional
        Rows each indicator file must have (receivers x directions; :func:`read_rows`).

    Returns
    -------
    list of dict
        Columns :data:`STUDY_COLUMNS`; ``contact_loss_flag`` is 1 for a confirmed
        contact-loss case, else 0.
    """
    cases, ind, resp = list(cases), list(indicator_paths), list(response_paths)
    if not len(cases) == len(ind) == len(resp):
        raise ValueError(f"one indicator and one response file per case: {len(cases)} cases, {len(ind)} indicator "
                         f"files, {len(resp)} response files")
    rows = []
    for case, ind_path, resp_path in zip(cases, ind, resp):
        h = response_health(resp_path)
        extra = {"contact_loss_flag": int(bool(h["contact_loss_flag"])),
                 "contact_loss_fraction": float(h["contact_loss_fraction"]),
                 "peak_to_static": float(h["peak_to_static"])}
        rows += [dict(r, case=case, **extra) for r in read_rows(ind_path, rows_per_case)]
    return rows


def write_rows(rows: list[dict], path=None, columns=COLUMNS) -> str:
    """CSV text of the rows (``columns``, default :data:`COLUMNS`); written atomically to
    ``path`` if given."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (f"{r[k]:.6g}" if isinstance(r[k], float) else r[k]) for k in columns})
    text = buf.getvalue()
    if path is not None:
        import os

        tmp = f"{path}.tmp"
        with open(tmp, "w") as fh:
            fh.write(text)
        os.replace(tmp, path)
    return text


class TableError(ValueError):
    """An indicator table that is not what the workflow wrote (header, row count, numbers)."""


_FLOAT_COLUMNS = ("distance_m", "ppv_m_s", "kbfmax_m_s", "vdb_db", "contact_loss_fraction", "peak_to_static")
_NON_NEGATIVE = ("distance_m", "ppv_m_s", "kbfmax_m_s", "contact_loss_fraction", "peak_to_static")


def read_rows(path, n_rows: int | None = None, rebuild: str = "indicators") -> list[dict]:
    """Rows of a CSV written by :func:`write_rows` (numbers as float, ``contact_loss_flag`` as int),
    checked: the header is :data:`COLUMNS` or :data:`STUDY_COLUMNS`, every row has every
    column, directions are x, y or z, numbers are finite (velocities and distances >= 0),
    and, if ``n_rows`` is given, there are exactly ``n_rows`` rows.

    Raises
    ------
    TableError
        Naming the file, the line and what is wrong, and the rule to rerun (``rebuild``).
    """
    hint = f"; rebuild it: `snakemake --forcerun {rebuild} <target>`"
    try:
        with open(path, newline="") as fh:
            reader = csv.reader(fh)
            header = next(reader, None)
            lines = list(reader)
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise TableError(f"{path}: cannot be read as an indicator table ({exc}){hint}") from None
    if header is None or tuple(header) not in (COLUMNS, STUDY_COLUMNS):
        raise TableError(f"{path}: header {header} is not an indicator table's: expected {list(COLUMNS)} or "
                         f"{list(STUDY_COLUMNS)}{hint}")
    out = []
    for lineno, fields in enumerate(lines, start=2):
        if len(fields) != len(header):
            raise TableError(f"{path}, line {lineno}: {len(fields)} fields, expected {len(header)} ({fields}){hint}")
        r = dict(zip(header, fields))
        if r["direction"] not in DIRECTIONS:
            raise TableError(f"{path}, line {lineno}: direction {r['direction']!r}, expected one of {DIRECTIONS}{hint}")
        for k in _FLOAT_COLUMNS:
            if k not in r:
                continue
            try:
                x = float(r[k])
            except ValueError:
                x = math.nan
            if not math.isfinite(x) or (k in _NON_NEGATIVE and x < 0):
                raise TableError(f"{path}, line {lineno}: {k} = {r[k]!r}, expected a finite number"
                                 f"{' >= 0' if k in _NON_NEGATIVE else ''}{hint}")
            r[k] = x
        if "contact_loss_flag" in r:
            if r["contact_loss_flag"] not in ("0", "1"):
                raise TableError(f"{path}, line {lineno}: contact_loss_flag = {r['contact_loss_flag']!r}, expected "
                                 f"0 or 1{hint}")
            r["contact_loss_flag"] = int(r["contact_loss_flag"])
        out.append(r)
    if n_rows is not None and len(out) != n_rows:
        cases = ", x cases" if tuple(header) == STUDY_COLUMNS else ""
        raise TableError(f"{path}: {len(out)} rows, expected {n_rows} (receivers x directions{cases}){hint}")
    return out
