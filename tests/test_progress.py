"""Progress lines: elapsed time and an estimate of what is left (railvib.progress)."""

import numpy as np
import pytest

from railvib import eigen, progress
from railvib.material import Material
from railvib.soil import layer_modes


def test_eta_extrapolates_the_rate_so_far():
    assert progress.eta(0.0, 0.25, now=100.0) == "100 s elapsed, about 300 s left"
    assert progress.eta(0.0, 1.0, now=30.0) == "30 s elapsed, about 0 s left"
    assert progress.eta(0.0, 0.5, now=1200.0) == "20.0 min elapsed, about 20.0 min left"
    assert progress.eta(0.0, 0.5, now=40000.0) == "11.1 h elapsed, about 11.1 h left"
    assert progress.eta(0.0, 0.0, now=5.0) == "5 s elapsed"          # nothing done yet: no estimate


def test_band_fraction_counts_modes_as_lambda_to_the_three_halves():
    assert progress.band_fraction(0.0, 0.0, 4.0) == 0.0
    assert progress.band_fraction(4.0, 0.0, 4.0) == 1.0
    assert progress.band_fraction(9.0, 0.0, 4.0) == 1.0
    assert progress.band_fraction(1.0, 0.0, 4.0) == pytest.approx(1 / 8)
    assert progress.band_fraction(1.0, -3.0, 4.0) == pytest.approx(1 / 8)   # a negative start counts from 0
    assert progress.band_fraction(2.0, 1.0, 1.0) == 1.0                      # an empty band is done


class _Diagonal:
    """(A - sigma I)^-1 of A = diag(d): the slicer's factor for a known spectrum."""

    def __init__(self, d):
        self.d = d

    def __call__(self, sigma):
        def solve(b, trans="N"):
            return b / (self.d - sigma) if b.ndim == 1 else b / (self.d - sigma)[:, None]
        return solve


def test_every_slice_line_says_what_is_left():
    d = np.linspace(1.0, 400.0, 300)
    lines = []
    band = eigen.sliced_spectrum(_Diagonal(d), d.size, 200.0, 400.0, slice_modes=30, symmetric=True,
                                 progress=lines.append)
    assert band.eigenvalues.size == np.count_nonzero(d <= 200.0)
    slices = [ln for ln in lines if ln.startswith("slice") and "certified up to" in ln]
    assert len(slices) >= 3
    assert all("elapsed, about" in ln and ln.endswith("left") for ln in slices[:-1])


def test_layer_classes_report_elapsed_and_left():
    lines = []
    layer_modes(size_m=(3.0, 4.0, 2.0), spacing_m=(0.5, 0.5, 0.4), material=Material(1.5e8, 0.3, 2000.0),
                f_max_hz=70.0, progress=lines.append)
    done = [ln for ln in lines if "classes done" in ln]
    assert len(done) == 8
    assert done[-1].split(";")[1].startswith(" 8 of 8 classes done") and "elapsed, about" in done[-1]


def test_enriched_layer_classes_report_elapsed_and_left():
    from railvib.enrich import Enrichment

    lines = []
    kw = dict(size_m=(6.0, 5.0, 2.0), spacing_m=(0.5, 0.5, 0.4), material=Material(1.0e8, 0.3, 2000.0), f_max_hz=60.0,
              enrichment=Enrichment(constraint_spacing_m=1.0))
    layer_modes(**kw, progress=lines.append)
    done = [ln for ln in lines if "classes done" in ln]
    assert len(done) == 8
    assert done[-1].split(";")[1].startswith(" 8 of 8 classes done") and "elapsed, about" in done[-1]
    layer_modes(**kw)


def test_a_dense_eigenproblem_says_how_long_it_should_take():
    from railvib import pencil

    lines = []
    G = np.random.default_rng(0).standard_normal((40, 40))
    pencil.geev_many([np.asfortranarray(G)], sym=False, say=lines.append)
    assert lines[0].startswith("  dgeev of size 40 started: expected about 0 s") and "size^3" in lines[0]
    assert lines[1].startswith("  dgeev of size 40 (right and left vectors): ")
