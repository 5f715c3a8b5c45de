"""Random vertical rail unevenness profiles, thesis Sec. 2.2 and Sec. 7.3.1.

PSD
---
The thesis (Eq. 1, after Garg & Dukkipati) uses the three-parameter form

    S(phi) = A phi2^2 (phi^2 + phi1^2) / (phi^4 (phi^2 + phi2^2))

for six track classes but prints no values. railvib uses the US FRA vertical-profile
classes (docs/train_and_rail.md) in the two-parameter form

    S(Omega) = k A_v Omega_c^2 / (Omega^2 (Omega^2 + Omega_c^2)),
    k = 0.25, Omega_c = 0.8245 rad/m,

A_v = 1.2107, 1.0181, 0.6816, 0.5376, 0.2095, 0.0339 cm^2 rad/m for classes 1 to 6,
which is Eq. (1) with ``phi1 -> 0``, ``phi2 = Omega_c``, ``A = k A_v``. FRA class 1 is
the poorest track (largest A_v) and class 6 the best (smallest A_v), as the thesis
uses them (class 1 "poorest", 3 "average", 6 "best"). ``S`` is a one-sided PSD in
m^2/(rad/m) of the wavenumber ``Omega = 2 pi / wavelength`` in rad/m: the profile
variance over a band is ``int S dOmega`` over positive ``Omega``.

Synthesis
---------
``r(y) = sum_n a_n cos(Omega_n y + theta_n)`` with ``theta_n`` uniform in [0, 2 pi)
drawn from ``numpy.random.default_rng(seed)`` (no other randomness), ``n_components``
log-spaced wavenumber bins over the band, ``Omega_n`` the geometric bin centre and
``a_n = sqrt(2 int_bin S dOmega)`` from the closed-form integral of S over the bin,
so the ensemble variance equals ``int_band S dOmega`` exactly (no quadrature error).

Band (documented default, 0.3 m to 304.8 m)
-------------------------------------------
The FRA fit covers wavelengths 1.524 m to 304.8 m (5 ft to 1000 ft). The model
resolves frequencies up to about 89 Hz (the thesis fixes the ground modes at 89 Hz,
Sec. 5.7); at the 100 km/h reference speed (27.8 m/s) that is a wavelength of
27.8 / 89 = 0.31 m, so the default band extends the FRA PSD down to 0.3 m (an
extrapolation of the FRA form, stated as such) and keeps the FRA upper limit 304.8 m.
For the profile to be sampled without aliasing, the spacing of ``y_m`` must be below
half the shortest wavelength (0.15 m by default).

Sign convention: ``r`` is the vertical deviation of the rail running surface from its
nominal level, in m, positive downwards (+z, as the ground model and
:mod:`railvib.contact`). The synthesised process is zero-mean Gaussian and symmetric,
so the sign only matters for deterministic defects.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "FRA_K",
    "FRA_OMEGA_C_RAD_M",
    "FRA_A_V_M2_RAD_M",
    "DEFAULT_WAVELENGTH_BAND_M",
    "psd",
    "psd_three_parameter",
    "band_variance",
    "profile",
    "plot_profile",
]

FRA_K = 0.25
"""FRA safety factor k of the two-parameter vertical-profile PSD (dimensionless)."""
FRA_OMEGA_C_RAD_M = 0.8245
"""FRA break wavenumber Omega_c in rad/m."""
FRA_A_V_M2_RAD_M = {1: 1.2107e-4, 2: 1.0181e-4, 3: 0.6816e-4,
                    4: 0.5376e-4, 5: 0.2095e-4, 6: 0.0339e-4}
"""FRA roughness constants A_v per track class in m^2 rad/m (docs/train_and_rail.md, cm^2 rad/m x 1e-4)."""
DEFAULT_WAVELENGTH_BAND_M = (0.3, 304.8)
"""Default (shortest, longest) wavelength in m; see the module docstring."""


def _class_params(track_class) -> tuple[float, float, float]:
    """``(A, phi1, phi2)`` of Eq. (1) for an FRA class."""
    try:
        key = int(track_class)
    except (TypeError, ValueError):
        key = None
    if key is None or key != track_class or key not in FRA_A_V_M2_RAD_M:
        raise ValueError(f"track_class must be one of {sorted(FRA_A_V_M2_RAD_M)} "
                         f"(FRA classes, 1 poorest ... 6 best); got {track_class!r}")
    return FRA_K * FRA_A_V_M2_RAD_M[key], 0.0, FRA_OMEGA_C_RAD_M


def psd_three_parameter(wavenumber_rad_m, a_m2_rad_m: float, phi1_rad_m: float,
                        phi2_rad_m: float) -> np.ndarray:
    """Thesis Eq. (1): ``A phi2^2 (phi^2 + phi1^2) / (phi^4 (phi^2 + phi2^2))``.

    Parameters
    ----------
    wavenumber_rad_m : array_like
        Spatial frequency ``phi`` in rad/m (> 0).
    a_m2_rad_m : float
        Roughness constant A in m^2 rad/m.
    phi1_rad_m, phi2_rad_m : float
        Break wavenumbers in rad/m.

    Returns
    -------
    ndarray
        One-sided PSD in m^2/(rad/m).
    """
    phi = np.asarray(wavenumber_rad_m, dtype=float)
    if np.any(phi <= 0.0):
        raise ValueError("wavenumber_rad_m must be > 0")
    p2 = phi * phi
    return a_m2_rad_m * phi2_rad_m**2 * (p2 + phi1_rad_m**2) / (p2 * p2 * (p2 + phi2_rad_m**2))


def psd(track_class: int, wavenumber_rad_m) -> np.ndarray:
    """FRA vertical-profile PSD of ``track_class`` (1 poorest ... 6 best), m^2/(rad/m).

    ``S(Omega) = k A_v Omega_c^2 / (Omega^2 (Omega^2 + Omega_c^2))`` (module docstring).

    Parameters
    ----------
    track_class : int
        FRA class 1 ... 6.
    wavenumber_rad_m : array_like
        Wavenumber ``Omega = 2 pi / wavelength`` in rad/m (> 0).

    Raises
    ------
    ValueError
        For a class outside 1 ... 6 (the message names it).
    """
    a, p1, p2 = _class_params(track_class)
    return psd_three_parameter(wavenumber_rad_m, a, p1, p2)


def _psd_antiderivative(phi, a, p1, p2):
    """Closed-form antiderivative of Eq. (1) in phi (partial fractions in phi^2)."""
    phi = np.asarray(phi, dtype=float)
    c_inv2 = (p2 * p2 - p1 * p1) / p2**4   # coefficient of 1/phi^2
    c_inv4 = p1 * p1 / (p2 * p2)           # coefficient of 1/phi^4
    c_lor = -c_inv2                        # coefficient of 1/(phi^2 + p2^2)
    return a * p2 * p2 * (-c_inv2 / phi - c_inv4 / (3.0 * phi**3)
                          + c_lor / p2 * np.arctan(phi / p2))


def _band_rad_m(wavelength_band_m) -> tuple[float, float]:
    try:
        lam_min, lam_max = (float(x) for x in wavelength_band_m)
    except (TypeError, ValueError):
        raise ValueError(f"wavelength_band_m must be (shortest, longest) in m; "
                         f"got {wavelength_band_m!r}") from None
    if not (0.0 < lam_min < lam_max < np.inf):
        raise ValueError(f"wavelength_band_m must satisfy 0 < shortest < longest; "
                         f"got {wavelength_band_m!r}")
    return 2.0 * np.pi / lam_max, 2.0 * np.pi / lam_min


def band_variance(track_class: int, wavenumber_band_rad_m) -> float:
    """``int S dOmega`` over ``[Omega_lo, Omega_hi]`` in rad/m: the profile variance, m^2."""
    lo, hi = (float(x) for x in wavenumber_band_rad_m)
    if not 0.0 < lo < hi:
        raise ValueError(f"wavenumber_band_rad_m must satisfy 0 < lo < hi; got {wavenumber_band_rad_m!r}")
    a, p1, p2 = _class_params(track_class)
    return float(_psd_antiderivative(hi, a, p1, p2) - _psd_antiderivative(lo, a, p1, p2))


def _components(track_class, wavelength_band_m, n_components):
    a, p1, p2 = _class_params(track_class)
    lo, hi = _band_rad_m(wavelength_band_m)
    n = int(n_components)
    if n != n_components or n < 1:
        raise ValueError(f"n_components must be a positive integer; got {n_components!r}")
    edges = np.geomspace(lo, hi, n + 1)
    power = np.diff(_psd_antiderivative(edges, a, p1, p2))  # int_bin S dOmega, m^2
    omega = np.sqrt(edges[:-1] * edges[1:])
    return omega, np.sqrt(2.0 * power)


def profile(track_class: int, y_m, seed: int,
            wavelength_band_m=DEFAULT_WAVELENGTH_BAND_M,
            n_components: int = 2000) -> np.ndarray:
    """Random vertical rail profile r(y) of an FRA track class, m (positive downwards).

    Sum of ``n_components`` cosines with random phases (module docstring); the same
    ``seed`` always gives the same profile, for any ``y_m``.

    Parameters
    ----------
    track_class : int
        FRA class 1 (poorest) ... 6 (best).
    y_m : array_like, shape (n_y,) or any
        Positions along the track in m.
    seed : int
        Seed of ``numpy.random.default_rng``; the only source of randomness.
    wavelength_band_m : (float, float)
        Shortest and longest wavelength in m, default (0.3, 304.8).
    n_components : int
        Number of log-spaced wavenumber bins (default 2000).

    Returns
    -------
    ndarray, same shape as ``y_m``
        Profile in m; ensemble variance ``band_variance(track_class, band)``.

    Raises
    ------
    ValueError
        For a bad class, band or ``n_components``, or a non-integer seed.
    """
    omega, amp = _components(track_class, wavelength_band_m, n_components)
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise ValueError(f"seed must be an integer; got {seed!r}")
    rng = np.random.default_rng(int(seed))
    theta = rng.uniform(0.0, 2.0 * np.pi, size=omega.size)
    y = np.asarray(y_m, dtype=float)
    flat = y.reshape(-1)
    out = np.empty_like(flat)
    chunk = max(1, 4_000_000 // omega.size)  # bound the (n_y, n_components) work array
    for s in range(0, flat.size, chunk):
        out[s:s + chunk] = np.cos(np.multiply.outer(flat[s:s + chunk], omega) + theta) @ amp
    return out.reshape(y.shape)


def plot_profile(track_classes=(1, 3, 6), y_m=None, seed: int = 0,
                 wavelength_band_m=DEFAULT_WAVELENGTH_BAND_M, n_components: int = 2000):
    """Figure of random rail profiles for several classes, like thesis Figure 7-13.

    Uses the object-oriented matplotlib API (``matplotlib.figure.Figure``, rendered
    by Agg on save), so no GUI backend or pyplot state is involved.

    Parameters
    ----------
    track_classes : sequence of int
        FRA classes to draw (default poorest 1, average 3, best 6).
    y_m : array_like, optional
        Positions in m; default 0 ... 50.05 m (the model length) every 0.05 m.
    seed : int
        Seed used for every class (same phases, different amplitudes).

    Returns
    -------
    matplotlib.figure.Figure
        One axes, profile in mm against y in m.
    """
    from matplotlib.figure import Figure

    y = np.arange(0.0, 50.05 + 1e-9, 0.05) if y_m is None else np.asarray(y_m, dtype=float)
    fig = Figure(figsize=(8.0, 3.5), layout="constrained")
    ax = fig.add_subplot()
    for c in track_classes:
        r = profile(c, y, seed, wavelength_band_m=wavelength_band_m, n_components=n_components)
        ax.plot(y, 1e3 * r, lw=0.9, label=f"class {c}")
    ax.set_xlabel("y along the track (m)")
    ax.set_ylabel("rail unevenness r (mm, +down)")
    ax.set_title(f"Random rail profiles, FRA classes, wavelengths "
                 f"{wavelength_band_m[0]:g}-{wavelength_band_m[1]:g} m, seed {seed}")
    ax.grid(True, alpha=0.3)
    ax.legend()
    return fig


def profile_function(track_class: int, seed: int, y_min_m: float, y_max_m: float,
                     wavelength_band_m=DEFAULT_WAVELENGTH_BAND_M, n_components: int = 2000,
                     points_per_wavelength: int = 40):
    """The profile of :func:`profile` sampled once on ``[y_min_m, y_max_m]`` and returned
    as a linear interpolant ``r(y)`` (m; 0 outside the interval).

    Spacing = shortest wavelength / ``points_per_wavelength`` (interpolation error
    about ``(pi / points_per_wavelength)^2 / 2`` of the shortest waves' amplitude:
    0.3 % for 40), so a time-stepping loop does not re-sum thousands of cosines at every
    step.
    """
    lo = float(min(wavelength_band_m))
    if not (y_max_m > y_min_m):
        raise ValueError(f"y_max_m must exceed y_min_m; got [{y_min_m}, {y_max_m}]")
    if int(points_per_wavelength) < 4:
        raise ValueError(f"points_per_wavelength must be >= 4; got {points_per_wavelength!r}")
    n = int(math.ceil((y_max_m - y_min_m) / (lo / int(points_per_wavelength)))) + 1
    y = np.linspace(float(y_min_m), float(y_max_m), n)
    r = profile(track_class, y, seed, wavelength_band_m, n_components)
    return lambda q: np.interp(q, y, r, left=0.0, right=0.0)
