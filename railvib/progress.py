"""Elapsed time and an estimate of what is left, for the progress lines of long stages.

A stage's log (``tail -f logs/<rule>/<key>.log``) gets one line per slice, class, round
or block of time steps; :func:`eta` is appended to those lines so that a user sees how
far a multi-hour job is and about when it ends. Standard library only.
"""

from __future__ import annotations

import time


def eta(t0: float, fraction: float, now: float | None = None) -> str:
    """``"120 s elapsed, about 300 s left"`` for work started at ``t0``
    (``time.perf_counter()``) of which ``fraction`` (0-1) is done, assuming the rest
    goes at the rate so far. Without a usable fraction only the elapsed time is given.

    >>> eta(0.0, 0.25, now=100.0)
    '100 s elapsed, about 300 s left'
    """
    elapsed = (time.perf_counter() if now is None else now) - t0
    if not (0.0 < fraction <= 1.0):
        return f"{_fmt(elapsed)} elapsed"
    return f"{_fmt(elapsed)} elapsed, about {_fmt(elapsed * (1.0 - fraction) / fraction)} left"


def band_fraction(lam_done: float, lam_start: float, lam_max: float) -> float:
    """Share of the eigenvalues below ``lam_max`` (rad^2/s^2) that lie below
    ``lam_done``, from a 3-D body's counting function N ~ lambda^(3/2) (Weyl), counted
    from ``lam_start``: the work of a spectrum slicer grows with the modes found."""
    lo = max(float(lam_start), 0.0)
    span = max(float(lam_max), 0.0) ** 1.5 - lo ** 1.5
    if span <= 0:
        return 1.0
    return min(1.0, max(0.0, (max(float(lam_done), lo) ** 1.5 - lo ** 1.5) / span))


def _fmt(seconds: float) -> str:
    if seconds < 600:
        return f"{seconds:.0f} s"
    if seconds < 36000:
        return f"{seconds / 60:.1f} min"
    return f"{seconds / 3600:.1f} h"
