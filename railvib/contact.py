"""Nonlinear Hertzian wheel-rail contact, thesis Sec. 5.2 (Eqs. 218-222).

Sign convention (differs from the thesis' vehicle equations, which have z up)
----------------------------------------------------------------------------
z is positive DOWNWARDS, as in the ground model (z grows downward from the surface).
``u_wheel`` and ``u_rail`` are vertical displacements of the wheel and of the rail
(at the contact point), positive downwards and measured from the static state;
``r`` is the rail unevenness, the downward deviation of the running surface from its
nominal level (positive = a dip, as :mod:`railvib.unevenness`). The running surface
then sits at ``u_rail + r`` and the wheel's lowest point at ``u_wheel``, and the Hertz
compression is

    delta = Delta_st + u_wheel - (u_rail + r),       Delta_st = (W / k_H)^(2/3),
    F = k_H delta^(3/2) for delta > 0, else 0 (loss of contact),

so ``F = W`` in static equilibrium. This is the reading (docs/train_and_rail.md, "Wheel-rail contact") of the garbled
Eq. (218), ``delta = Delta_st + u_r + r - u_w``, written for z positive upwards: every
vertical quantity changes sign with the axis. ``F >= 0`` is the compressive contact
force; the rail receives ``+F`` (downwards) and the wheel ``-F`` (upwards), i.e. with
the weight the wheel DOF sees ``W - F`` (Eqs. 221-222 with z down).

Hertz constant
--------------
:func:`hertz_constant` uses Hertz's theory of elliptical contact (Johnson, *Contact
Mechanics*, 1985, Sec. 4.2): wheel rolling radius ``R_w`` (curvature in the rolling
plane) crossed with the rail-head transverse radius ``R_r`` (the wheel's transverse
profile and the rail's longitudinal line taken straight). With
``A = 1/(2 R_w)``, ``B = 1/(2 R_r)`` and ``E* = E / (2 (1 - nu^2))`` (identical wheel
and rail steel), the ellipse eccentricity ``e`` solves

    B/A = [E(e)/(1 - e^2) - K(e)] / [K(e) - E(e)]          (if B >= A; else swap)

(``K``, ``E`` complete elliptic integrals of modulus ``e``), and for a load P

    a^3 = 3 P (K - E) / (2 pi E* e^2 A),   delta = 3 P K / (2 pi E* a),

so ``P = k_H delta^(3/2)`` with ``k_H = P / delta^(3/2)`` independent of P. For
``R_w = R_r`` this reduces to ``k_H = (4/3) E* sqrt(R)``. Defaults: rail head radius
0.30 m (UIC 60 crown), ``E = 210 GPa`` and ``nu = 0.25`` (the thesis' rail steel,
Tables 6-3 and 7-1); ``R_w = 0.46 m`` gives 0.914e11 N/m^1.5 (``nu = 0.3``: 0.941e11;
a 0.46 m wheel on a 0.46 m crown, the circular case: 1.01e11). The equivalent-sphere
shortcut ``(4/3) E* sqrt(sqrt(R_w R_r))`` gives 0.910e11, 0.4 % lower.
"""

from __future__ import annotations

import numpy as np

from railvib._checks import positive
from scipy import optimize, special

__all__ = [
    "hertz_constant",
    "static_deflection",
    "linearised_stiffness",
    "contact_force",
]


_positive = positive  # shared check (railvib._checks)


def _ellipse_ratio(e: float) -> float:
    m = e * e  # scipy's ellipk/ellipe take the parameter m = e^2
    k, ee = special.ellipk(m), special.ellipe(m)
    return (ee / (1.0 - m) - k) / (k - ee)


def hertz_constant(wheel_radius_m: float = 0.46, rail_head_radius_m: float = 0.30,
                   E: float = 2.1e11, nu: float = 0.25) -> float:
    """Hertz contact constant ``k_H`` (``F = k_H delta^1.5``) of a wheel on a rail, N/m^1.5.

    Elliptical Hertz contact of crossed cylinders (module docstring).

    Parameters
    ----------
    wheel_radius_m : float
        Wheel rolling radius in m (default 0.46 m).
    rail_head_radius_m : float
        Transverse radius of the rail head in m (default 0.30 m, UIC 60). ``inf``
        gives a line-like contact limit and is not allowed.
    E : float
        Young's modulus of wheel and rail steel in Pa (default 210 GPa).
    nu : float
        Poisson's ratio (default 0.25, the thesis' rail), ``0 <= nu < 0.5``.

    Returns
    -------
    float
        ``k_H`` in N/m^1.5 (0.914e11 for the defaults).
    """
    r_w = _positive(wheel_radius_m, "wheel_radius_m")
    r_r = _positive(rail_head_radius_m, "rail_head_radius_m")
    e_mod = _positive(E, "E")
    if not 0.0 <= float(nu) < 0.5:
        raise ValueError(f"nu must satisfy 0 <= nu < 0.5; got {nu!r}")
    e_star = e_mod / (2.0 * (1.0 - float(nu) ** 2))
    a_c, b_c = sorted((1.0 / (2.0 * r_w), 1.0 / (2.0 * r_r)))  # A <= B
    ratio = b_c / a_c
    if ratio - 1.0 < 1e-9:  # circular contact, R = R_w = R_r
        return float(4.0 / 3.0 * e_star * np.sqrt(r_w))
    e = optimize.brentq(lambda x: _ellipse_ratio(x) - ratio, 1e-6, 1.0 - 1e-15, xtol=1e-15)
    m = e * e
    k, ee = special.ellipk(m), special.ellipe(m)
    a_semi = (3.0 * (k - ee) / (2.0 * np.pi * e_star * m * a_c)) ** (1.0 / 3.0)  # for P = 1 N
    delta = 3.0 * k / (2.0 * np.pi * e_star * a_semi)
    return float(delta ** -1.5)


def static_deflection(W, k_h):
    """Static Hertz compression ``Delta_st = (W / k_H)^(2/3)``, thesis Eq. (220), m.

    Parameters
    ----------
    W : float or array_like
        Static wheel load in N (>= 0; for the half model the load on one rail).
    k_h : float
        Hertz constant in N/m^1.5.
    """
    k = _positive(k_h, "k_h")
    w = np.asarray(W, dtype=float)
    if np.any(w < 0.0) or not np.all(np.isfinite(w)):
        raise ValueError(f"W must be finite and >= 0; got {W!r}")
    out = (w / k) ** (2.0 / 3.0)
    return float(out) if out.ndim == 0 else out


def linearised_stiffness(W, k_h):
    """Tangent contact stiffness at the static state, ``1.5 k_H Delta_st^0.5``, N/m."""
    d = static_deflection(W, k_h)
    return 1.5 * _positive(k_h, "k_h") * np.sqrt(d)


def contact_force(u_rail, u_wheel, r, W, k_h):
    """Hertzian contact force ``F >= 0`` (N), vectorised; thesis Eq. (218), z down.

    ``delta = Delta_st + u_wheel - u_rail - r``; ``F = k_H delta^1.5`` if ``delta > 0``
    else 0 (module docstring for the signs).

    Parameters
    ----------
    u_rail, u_wheel : array_like
        Rail and wheel displacement from the static state, m, positive downwards.
    r : array_like
        Rail unevenness at the contact point, m, positive downwards (a dip).
    W : float or array_like
        Static wheel load in N (defines ``Delta_st``).
    k_h : float
        Hertz constant in N/m^1.5.

    Returns
    -------
    ndarray or float
        Compressive contact force in N, broadcast shape of the inputs. The rail is
        loaded by ``+F`` (downwards), the wheel by ``-F``.
    """
    k = _positive(k_h, "k_h")
    delta = (static_deflection(W, k) + np.asarray(u_wheel, dtype=float)
             - np.asarray(u_rail, dtype=float) - np.asarray(r, dtype=float))
    out = k * np.maximum(delta, 0.0) ** 1.5
    return float(out) if np.ndim(out) == 0 else out
