"""One isotropic linear elastic material: the soil layers, the track solids, the dampers.

:class:`Material` holds Young's modulus, Poisson's ratio, the density and the Rayleigh
damping coefficients, checks them once when it is made, and derives the quantities
the model uses (thesis Eqs. 3-6):

* the Lame constants ``lambda = E nu / ((1 + nu)(1 - 2 nu))``, ``mu = E / (2 (1 + nu))``;
* the P-wave speed ``V_P = sqrt(E (1 - nu) / ((1 + nu)(1 - 2 nu) rho))`` (= sqrt((lambda
  + 2 mu) / rho));
* the S-wave speed ``V_S = sqrt(E / (2 (1 + nu) rho))`` (= sqrt(mu / rho));
* the Rayleigh-wave speed ``V_R``, the root in (0, V_S) of the Rayleigh equation
  (:func:`rayleigh_speed_ratio`);
* the Rayleigh damping ratio ``zeta(f) = alpha / (2 omega) + beta omega / 2``.

Every other module takes these from here, so each formula is written once.

The module is imported while Snakemake parses the workflow (railvib.config, railvib.naming):
standard library only.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, fields

__all__ = ["Material", "rayleigh_speed_ratio"]

_RANGES = {
    # field: (low, high, low open, high open)
    "youngs_modulus_pa": (0.0, math.inf, True, True),
    "poisson_ratio": (-1.0, 0.5, True, True),
    "density_kg_m3": (0.0, math.inf, True, True),
    "alpha_1_s": (0.0, math.inf, False, True),
    "beta_s": (0.0, math.inf, False, True),
}
_UNITS = {"youngs_modulus_pa": "Pa", "poisson_ratio": "-", "density_kg_m3": "kg/m^3", "alpha_1_s": "1/s",
          "beta_s": "s"}


def _range_text(lo: float, hi: float, lo_open: bool, hi_open: bool) -> str:
    return f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"


def rayleigh_speed_ratio(poisson_ratio: float) -> float:
    """``V_R / V_S`` of a homogeneous half space (thesis Eq. 6).

    Solves the Rayleigh equation ``(2 - k^2)^2 = 4 sqrt(1 - k^2) sqrt(1 - k^2 / a^2)``
    for ``k = V_R / V_S`` in (0.5, 1), ``a^2 = (V_P / V_S)^2 = 2 (1 - nu) / (1 - 2 nu)``,
    by bisection to round-off (0.9194 for nu = 1/4, Pekeris' ``sqrt(2 - 2 / sqrt 3)``).

    Parameters
    ----------
    poisson_ratio : float
        Poisson's ratio nu, -1 < nu < 0.5.

    Returns
    -------
    float
        ``V_R / V_S`` (-).
    """
    nu = float(poisson_ratio)
    lo, hi, lo_open, hi_open = _RANGES["poisson_ratio"]
    if not (lo < nu < hi):
        raise ValueError(f"poisson_ratio = {poisson_ratio!r} is outside the allowed range "
                         f"{_range_text(lo, hi, lo_open, hi_open)}")
    a2 = 2 * (1 - nu) / (1 - 2 * nu)

    def g(k):
        k2 = k * k
        return (2 - k2) ** 2 - 4 * math.sqrt(1 - k2) * math.sqrt(1 - k2 / a2)

    lo, hi = 0.5, 0.9999999
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if g(lo) * g(mid) <= 0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


@dataclass(frozen=True)
class Material:
    """An isotropic linear elastic material with Rayleigh damping, checked when made.

    Parameters
    ----------
    youngs_modulus_pa : float
        Young's modulus E in Pa, > 0.
    poisson_ratio : float
        Poisson's ratio nu (-), -1 < nu < 0.5.
    density_kg_m3 : float
        Density rho in kg/m^3, > 0.
    alpha_1_s : float
        Mass-proportional Rayleigh coefficient alpha in 1/s (``C = alpha M + beta K``),
        >= 0; default 0.
    beta_s : float
        Stiffness-proportional Rayleigh coefficient beta in s, >= 0; default 0.

    Raises
    ------
    ValueError
        Naming the field, its value and the allowed range, for a value that is not a
        real number (a string, a bool) or not finite and in its range.
    """

    youngs_modulus_pa: float
    poisson_ratio: float
    density_kg_m3: float
    alpha_1_s: float = 0.0
    beta_s: float = 0.0

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            lo, hi, lo_open, hi_open = _RANGES[f.name]
            allowed = _range_text(lo, hi, lo_open, hi_open)
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise ValueError(f"Material {f.name} = {value!r} is not a number; allowed: a number in "
                                 f"{allowed} ({_UNITS[f.name]})")
            x = float(value)
            ok = (math.isfinite(x) and (x > lo if lo_open else x >= lo) and (x < hi if hi_open else x <= hi))
            if not ok:
                raise ValueError(f"Material {f.name} = {value!r} is outside the allowed range {allowed} "
                                 f"({_UNITS[f.name]})")
            object.__setattr__(self, f.name, x)

    @classmethod
    def from_mapping(cls, d) -> "Material":
        """The material of a config entry with the keys ``youngs_modulus_pa``,
        ``poisson_ratio``, ``density_kg_m3`` (other keys are ignored; the damping is 0:
        the config gives it per soil or per track, not per layer)."""
        return cls(d["youngs_modulus_pa"], d["poisson_ratio"], d["density_kg_m3"])

    def scaled(self, *, youngs_modulus_ratio: float = 1.0, density_ratio: float = 1.0) -> "Material":
        """The material with E and rho multiplied by the given ratios (Sec. 3.11)."""
        return Material(self.youngs_modulus_pa * youngs_modulus_ratio, self.poisson_ratio,
                        self.density_kg_m3 * density_ratio, self.alpha_1_s, self.beta_s)

    @property
    def lame(self) -> tuple[float, float]:
        """Lame constants ``(lambda, mu)`` in Pa."""
        e, nu = self.youngs_modulus_pa, self.poisson_ratio
        return e * nu / ((1 + nu) * (1 - 2 * nu)), e / (2 * (1 + nu))

    @property
    def shear_modulus_pa(self) -> float:
        """mu = E / (2 (1 + nu)) in Pa."""
        return self.lame[1]

    @property
    def shear_wave_speed_m_s(self) -> float:
        """V_S = sqrt(E / (2 (1 + nu) rho)) in m/s."""
        return math.sqrt(self.youngs_modulus_pa / (2 * (1 + self.poisson_ratio) * self.density_kg_m3))

    @property
    def p_wave_speed_m_s(self) -> float:
        """V_P = sqrt(E (1 - nu) / ((1 + nu) (1 - 2 nu) rho)) in m/s."""
        nu = self.poisson_ratio
        return math.sqrt(self.youngs_modulus_pa * (1 - nu) / ((1 + nu) * (1 - 2 * nu) * self.density_kg_m3))

    @property
    def rayleigh_wave_speed_m_s(self) -> float:
        """V_R in m/s (:func:`rayleigh_speed_ratio` times V_S)."""
        return self.shear_wave_speed_m_s * rayleigh_speed_ratio(self.poisson_ratio)

    def damping_ratio(self, freq_hz: float) -> float:
        """Rayleigh damping ratio ``alpha / (2 omega) + beta omega / 2`` (-) at ``freq_hz`` > 0."""
        omega = 2 * math.pi * float(freq_hz)
        if not (math.isfinite(omega) and omega > 0):
            raise ValueError(f"freq_hz must be positive and finite; got {freq_hz!r}")
        return self.alpha_1_s / (2 * omega) + self.beta_s * omega / 2

    def as_dict(self) -> dict:
        """The fields as a dict of floats (for provenance)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}
