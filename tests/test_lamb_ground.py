"""Lamb's problem on a ground the library builds: the model against Pekeris.

A homogeneous held SBP block (E = 150 MPa, nu = 0.25, rho = 2000 kg/m^3;
25 x 20.15 x 10 m, 1 m cells; the ends y = 0, y = L_y and the symmetry plane x = 0 held
at every point, railvib.soil.HELD_FACES), its modes to 36 Hz, Lysmer dampers on the
bottom and the far side on the SBP face quadrature (railvib.ground.absorbing_ground),
no material damping. A vertical 12 Hz Ricker force on the surface at x = 0.5 m,
y = L_y / 2 (the half model: its image in x = 0 is the other half of the load). The
vertical surface velocity at r = 3 ... 9 m (railvib.surface, the surface_irf rule's
functions) against Pekeris' closed form for the half-space under the load and its image
(railvib.lamb), before the first reflection: the Rayleigh pulse's peak within 10 % and
its arrival within 2 % of the travel time r / V_R (the cross-correlation lag).

This is the whole of the ground chain but the coupling of layers, which
tests/test_ground_sbp.py shows equal to the single block (held layers coupled at every
interface point: lowest 50 frequencies within 0.15 %). Measured (2026-12-22): peak
0.990-1.070 times Pekeris', arrival error +0.0 to +1.95 %, 595 modes.

What it does not show: the agreement is partly a cancellation of discretisation
errors. The same block with 0.5 m cells in z (20 cells) gives 1.050-1.169 and
+1.6 to +4.7 %, and the default's three-layer ground (0.375-0.5 m in z,
``python benchmarks/lamb_ground.py --points all``) 1.06-1.18: the layering is not the
cause (the layered ground equals the block at its z spacing); the 1 m in-plane grid
(4.8 points per S wavelength at 36 Hz) is the suspect (benchmarks/README.md).
"""

from __future__ import annotations

import numpy as np
import pytest

from railvib import ground, modal, surface
from railvib.material import Material
from railvib.soil import layer_modes

E, NU, RHO = 150e6, 0.25, 2000.0
LX, LY, LZ, H, NZ = 25.0, 20.15, 10.0, 1.0, 10
F_MAX, F_RICKER = 36.0, 12.0
X_LOAD = 0.5
RADII = np.arange(3.0, 10.0, 1.0)
MATERIAL = dict(youngs_modulus_pa=E, poisson_ratio=NU, density_kg_m3=RHO)


@pytest.fixture(scope="module")
def comparison():
    block = layer_modes(size_m=(LX, LY, LZ), spacing_m=(H, H, LZ / NZ), material=Material(E, NU, RHO), f_max_hz=F_MAX,
                        scheme="sbp4", held=True)
    dms = modal.damp(ground.place_layer(block, 0.0, "layer_1"), beta_s=0.0)
    mats = [dict(name="layer_1", thickness_m=LZ, **MATERIAL)]
    recv = np.column_stack([X_LOAD + RADII, np.full(RADII.size, LY / 2)])
    ab = ground.absorbing_ground(dms, mats, size_x_m=LX, size_y_m=LY, spacing_m=H, nz_cells=NZ,
                                 receivers_xy_m=recv, track_half_width_m=1.0, scheme="sbp4")
    t = np.arange(0.0, 0.4, 5e-4)
    resp = surface.surface_response(ab, source_xy_m=(X_LOAD, LY / 2), distances_m=RADII, t_s=t,
                                    ricker_hz=F_RICKER, freq_hz=[F_RICKER])
    return surface.rayleigh_comparison(resp, surface.half_space_reference(resp, MATERIAL), MATERIAL)


def test_rayleigh_peak_within_ten_percent_of_pekeris(comparison):
    ratios = np.array([c["peak_ratio"] for c in comparison])
    print("peak model / Pekeris at 3-9 m:", np.round(ratios, 3))
    assert np.all(np.abs(ratios - 1.0) < 0.10), ratios


def test_rayleigh_arrival_within_two_percent_of_the_travel_time(comparison):
    err = np.array([c["arrival_error"] for c in comparison])
    print("arrival error / (r / V_R) at 3-9 m:", np.round(err, 4))
    assert np.all(np.abs(err) < 0.02), err
