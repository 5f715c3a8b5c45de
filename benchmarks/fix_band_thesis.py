"""Benchmark: the constrained band solver of the ground coupling/fixing at thesis size.

The thesis' ground coupling (2.8 h) and fixing (1.1 h, Table 5-1) reduce the stacked
layer modes under the interface and fixing constraints. Here that step is the
reduction :func:`railvib.reduce.constrained_modes` (``method="band"``: spectrum
slicing of the bordered problem by block shift-invert Arnoldi), which
:func:`railvib.modal.join` (``couple_ground``, ``fix_ground``) calls.

The modal set is synthetic but of the thesis' size and structure (the cost depends
only on the sizes): ``--modes`` stacked layer modes whose counting function grows as
f^2.2 (measured on the thesis layer 1: 12,079 modes to 100 Hz), half of them below
the band's end; ``--rows`` dense constraint rows whose participation decays with
frequency as the test problems' do; a non-symmetric part (``--skew``) as the W-AFDA
layers have (left rows differ from right rows). Default: 30,000 modes (layers 1-3 and
their residual vectors) and 4,000 rows (two interfaces and the fixed faces at the
1.95 m lattice), band to 89 Hz.

With ``--classes 2`` the modes and rows form two independent symmetry classes (modes
alternate between them, each row acts on one class only), as the y-mirror parity
makes them for the ground (:func:`railvib.ground.y_mirror_classes`); the reduction
then runs per class (``railvib.reduce.constrained_by_class``), unless ``--no-split``
asks for the one reduction of the whole problem, for comparison.

Run by hand (not part of the tests)::

    python benchmarks/fix_band_thesis.py [--modes 30000] [--rows 4000] [--classes 2 [--no-split]]
                                         [--f-band 89] [--slice-modes K] [--concurrent P]
                                         [--stop-free N]

``--stop-free N`` ends the band at the N-th free eigenvalue: the slices of a thesis-size
problem, in minutes (e.g. ``--modes 23500 --rows 1570 --stop-free 2600``, one mirror
class of the thesis fixing, 1,684 constrained eigenvalues to 44.8 Hz).

Prints wall time, peak resident memory, modes found and the health figures, and
appends a JSON line to benchmarks/results.jsonl.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

from _record import append_record, self_peak_rss_gb
from railvib import bandsolve, modal, reduce
from railvib.modal import SpectrumWarning


def synthetic_problem(n_modes: int, n_rows: int, f_band_hz: float, skew: float, seed: int, n_classes: int = 1):
    """Stacked modal eigenvalues (rad^2/s^2), right/left constraint rows and the class
    label of each mode (mode i in class i mod n_classes; row j acts on class j mod
    n_classes only)."""
    rng = np.random.default_rng(seed)
    f_top = f_band_hz * 2.0 ** (1 / 2.2)             # half of the modes below the band's end
    freq_hz = f_top * (np.arange(n_modes) / n_modes) ** (1 / 2.2)
    freq_hz[:18] = 0.0                               # three free layers: 18 rigid modes
    omega2 = (2 * np.pi * freq_hz) ** 2
    weight = 1.0 / np.sqrt(1.0 + omega2 / omega2.max() * 50)
    S_r = rng.standard_normal((n_rows, n_modes)) * weight
    S_l = S_r + skew * rng.standard_normal((n_rows, n_modes)) * weight if skew else None
    classes = np.arange(n_modes) % n_classes
    if n_classes > 1:
        other = (np.arange(n_rows) % n_classes)[:, None] != classes[None, :]
        S_r[other] = 0.0
        if S_l is not None:
            S_l[other] = 0.0
    return omega2, S_r, S_l, classes


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--modes", type=int, default=30_000, help="stacked layer modes")
    ap.add_argument("--rows", type=int, default=4_000, help="constraint rows")
    ap.add_argument("--f-band", type=float, default=89.0, help="band end, Hz")
    ap.add_argument("--skew", type=float, default=0.05, help="left rows = right rows + skew x noise (0: symmetric)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--classes", type=int, default=1, help="independent symmetry classes (2: the y-mirror)")
    ap.add_argument("--no-split", action="store_true", help="with --classes: one reduction of the whole problem")
    ap.add_argument("--slice-modes", type=int, default=None,
                    help="eigenvalues per slice (default: the rule of bandsolve.band_slice_modes)")
    ap.add_argument("--stop-free", type=int, default=None,
                    help="solve only up to the N-th free eigenvalue (a part of the band, for probes)")
    ap.add_argument("--concurrent", type=int, default=None,
                    help="slices solved at once, solves batched (default: bandsolve.BAND_CONCURRENT)")
    args = ap.parse_args()
    if args.classes < 1:
        ap.error(f"--classes must be >= 1; got {args.classes}")
    if args.slice_modes is not None:
        if args.slice_modes < 2:
            ap.error(f"--slice-modes must be >= 2; got {args.slice_modes}")
        bandsolve.BAND_SLICE_MODES_MIN = bandsolve.BAND_SLICE_MODES = args.slice_modes
    if args.concurrent is not None:
        if args.concurrent < 1:
            ap.error(f"--concurrent must be >= 1; got {args.concurrent}")
        bandsolve.BAND_CONCURRENT = args.concurrent
    omega2, S_r, S_l, classes = synthetic_problem(args.modes, args.rows, args.f_band, args.skew, args.seed,
                                                  args.classes)
    w2_max = (2 * np.pi * args.f_band) ** 2
    if args.stop_free is not None:
        if not 0 < args.stop_free < args.modes:
            ap.error(f"--stop-free must be between 1 and --modes - 1; got {args.stop_free}")
        w2_max = float(np.sort(omega2)[args.stop_free])
    say = lambda line: print(line, flush=True)  # noqa: E731
    split = args.classes > 1 and not args.no_split
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpectrumWarning)
        if split:
            w2, Qr, Ql, health = reduce.constrained_by_class(omega2, S_r, S_l, w2_max, modal.RANK_RTOL,
                                                             "realify", "band", say, classes)
        else:
            w2, Qr, Ql, health = reduce.constrained_modes(omega2, S_r, S_l, w2_max, modal.RANK_RTOL,
                                                           method="band", progress=say)
    wall = time.perf_counter() - t0
    peak_gb = self_peak_rss_gb()
    keys = ("modes_kept", "constraint_rank", "band_solver_slices", "band_solver_overlap_checked",
            "band_solver_overlap_mismatch", "band_solver_rounds", "orthogonality_error", "stiffness_error_rel",
            "constraint_residual_rel", "n_complex_realified", "band_solver_seconds")
    record = dict(benchmark="fix_band_thesis", modes_in=args.modes, rows=args.rows, f_band_hz=args.f_band,
                  stop_free=args.stop_free, f_stop_hz=round(float(np.sqrt(w2_max) / (2 * np.pi)), 3),
                  skew=args.skew, seed=args.seed, classes=args.classes, split=split,
                  slice_modes=args.slice_modes or "rule", concurrent=bandsolve.BAND_CONCURRENT,
                  wall_s=round(wall, 1), peak_rss_gb=round(peak_gb, 2),
                  health={k: health.get(k) for k in keys}, machine="2 cores, 24 GiB",
                  date=time.strftime("%Y-%m-%d"))
    append_record(record)


if __name__ == "__main__":
    main()
