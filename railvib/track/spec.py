"""Track parameters: the config dictionary, its validation and the thesis tables.

The track section of the config is a flat dictionary with SI units in the key
names (see :data:`DEFAULT_TRACK`, built from thesis Tables 7-1 and 7-2). It is
turned into a frozen :class:`TrackSpec` by :meth:`TrackSpec.from_config`, which
rejects unknown keys and out-of-range values with a ``ValueError`` naming the
key, the value and the allowed range.

Geometry conventions (docs/conventions.md): x lateral, x = 0 the track centre line (a
symmetry plane: the model is the half x >= 0), y along the track from 0 to
``length_m``, z vertical and growing DOWNWARDS with z = 0 at the ground surface,
so the track sits at negative z. Widths in the config are FULL widths as in the
thesis tables; the half model uses half of them.

Stiffness values are quoted as in the thesis and converted to the half model
where they act:

* rail pad (Tables 7-2, 7-10): per rail seat, i.e. per pad under one rail; the
  half model has one rail, so it gets the full value;
* under-sleeper pad (Table 8-1): per sleeper (whole sleeper, both rails). The
  values are a bedding modulus of 0.05 / 0.10 / 0.20 N/mm^3 times the sleeper
  base 2.4 m x 0.24 m = 0.576 m^2 (57.6 MN/m = 0.1e9 N/m^3 * 0.576 m^2), which
  shows that they are whole-sleeper values; the half sleeper gets half;
* under-ballast mat (Table 8-2): total over the full-width ballast base of the
  thesis' model (3.96 m x 50.05 m, key ``reference_length_m``), i.e. a bedding
  modulus of 0.0075 / 0.015 / 0.025 N/mm^3, kept per unit area for a model of
  another length; the half model gets half its full-width total. (Read per half
  model instead, the moduli would double; the thesis does not say.)
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

from railvib.material import Material

# ---------------------------------------------------------------- thesis tables
#: Table 7-9: rail section area (m^2) and vertical bending inertia (m^4).
RAIL_PROFILES = {
    "UIC50": {"area_m2": 63.54e-4, "inertia_m4": 1940e-8},
    "UIC54": {"area_m2": 68.86e-4, "inertia_m4": 2127e-8},
    "UIC60": {"area_m2": 76.70e-4, "inertia_m4": 3038.3e-8},
}

#: Table 7-10: rail pads (per rail seat).
RAIL_PADS = {
    "soft": {"pad_stiffness_n_m": 60e6, "pad_damping_n_s_m": 52e3, "pad_thickness_m": 0.010},
    "reference": {"pad_stiffness_n_m": 90e6, "pad_damping_n_s_m": 30e3, "pad_thickness_m": 0.010},
    "stiff": {"pad_stiffness_n_m": 180e6, "pad_damping_n_s_m": 28e3, "pad_thickness_m": 0.010},
}

#: Table 8-1: under-sleeper pads (per whole sleeper).
UNDER_SLEEPER_PADS = {
    "soft": {"stiffness_n_m": 28.8e6, "damping_n_s_m": 1.44e6, "thickness_m": 0.010},
    "medium": {"stiffness_n_m": 57.6e6, "damping_n_s_m": 2.88e6, "thickness_m": 0.010},
    "stiff": {"stiffness_n_m": 115.2e6, "damping_n_s_m": 5.76e6, "thickness_m": 0.010},
}

#: Table 8-2: under-ballast mats (total over the full-width ballast base of the
#: thesis' 50.05 m model; a model of another length keeps the per-area value).
UNDER_BALLAST_MATS = {
    "soft": {"stiffness_n_m": 1485e6, "damping_n_s_m": 7.4e6, "thickness_m": 0.010, "reference_length_m": 50.05},
    "medium": {"stiffness_n_m": 2970e6, "damping_n_s_m": 14.9e6, "thickness_m": 0.010, "reference_length_m": 50.05},
    "stiff": {"stiffness_n_m": 4950e6, "damping_n_s_m": 24.8e6, "thickness_m": 0.010, "reference_length_m": 50.05},
}

#: Table 7-12 (+ Sec. 7.3.6): embankment under the subgrade. Only E is printed for
#: the three cases; "medium" is the top soil layer of Table 7-3 (E 150 MPa,
#: nu 0.3, rho 2000), and nu, rho of "soft"/"stiff" are ASSUMED equal to it.
EMBANKMENTS = {
    name: {"height_m": 3.0, "top_width_m": 7.0, "bottom_width_m": 17.4,
           "youngs_modulus_pa": e, "poisson_ratio": 0.3, "density_kg_m3": 2000.0,
           "mesh_size_m": None, "receiver_x_m": [5.0, 7.0], "receiver_y_m": None}
    for name, e in (("soft", 75e6), ("medium", 150e6), ("stiff", 300e6))
}

#: Table 7-11: Young's moduli of ballast, subballast, subgrade.
TRACK_STIFFNESS_VARIANTS = {
    "softer": {"ballast": 40e6, "subballast": 100e6, "subgrade": 60e6},
    "reference": {"ballast": 80e6, "subballast": 200e6, "subgrade": 120e6},
    "stiffer": {"ballast": 160e6, "subballast": 400e6, "subgrade": 240e6},
}


def _layer(name, height, top, bottom, e, nu, rho):
    return {"name": name, "height_m": height, "top_width_m": top, "bottom_width_m": bottom,
            "youngs_modulus_pa": e, "poisson_ratio": nu, "density_kg_m3": rho}


#: The reference track of the parametric study (Tables 7-1, 7-2; UIC 60).
DEFAULT_TRACK = {
    "length_m": 50.05,               # Sec. 5.3: 77 sleepers at 0.65 m
    "mesh_size_m": 0.10,             # Sec. 5.3 (tests use coarser meshes)
    "end_condition": "clamped",      # Sec. 5.3: all DOFs fixed on y = 0, length; or "sliding"
    "rail_profile": "UIC60",         # Table 7-9
    "rail_area_m2": None,            # None: from rail_profile
    "rail_inertia_m4": None,         # None: from rail_profile (vertical bending)
    "rail_youngs_modulus_pa": 210e9,  # Table 7-1
    "rail_poisson_ratio": 0.25,
    "rail_density_kg_m3": 7900.0,
    "rail_x_m": 0.75,                # ASSUMED: half of ~1.5 m rail centre distance
    "rail_beam": "timoshenko",       # or "euler-bernoulli"
    "rail_shear_coefficient": 0.4,   # ASSUMED (typical UIC 60 vertical value)
    "pad_stiffness_n_m": 90e6,       # Table 7-2, per rail seat
    "pad_damping_n_s_m": 30e3,
    "pad_thickness_m": 0.010,
    "sleeper_spacing_m": 0.65,
    "sleeper_height_m": 0.200,
    "sleeper_width_m": 2.400,        # across the track (full)
    "sleeper_length_m": 0.240,       # along the track
    "sleeper_youngs_modulus_pa": 30e9,
    "sleeper_poisson_ratio": 0.4,
    "sleeper_density_kg_m3": 2600.0,
    "layers": [                      # top to bottom, full widths
        _layer("ballast", 0.300, 3.000, 3.960, 80e6, 0.35, 2000.0),
        _layer("subballast", 0.300, 3.960, 4.920, 200e6, 0.35, 2000.0),
        _layer("subgrade", 0.400, 4.920, 6.200, 120e6, 0.35, 2000.0),
    ],
    "embankment": None,              # or a dict like EMBANKMENTS["medium"]
    "under_sleeper_pad": None,       # or a dict like UNDER_SLEEPER_PADS["medium"]
    "under_ballast_mat": None,       # or a dict like UNDER_BALLAST_MATS["medium"]
}

#: The validation track of Chapter 6 (Tables 6-2, 6-3). The thesis length 50.05 m
#: is not a multiple of 0.60 m: 83 sleepers are centred with 0.425 m end bays.
VALIDATION_TRACK = {
    **copy.deepcopy(DEFAULT_TRACK),
    "pad_stiffness_n_m": 120e6, "pad_damping_n_s_m": 4e3,
    "sleeper_spacing_m": 0.600, "sleeper_height_m": 0.205, "sleeper_width_m": 2.500,
    "sleeper_length_m": 0.285, "sleeper_density_kg_m3": 2054.0,
    "layers": [
        _layer("ballast", 0.300, 3.120, 4.120, 100e6, 0.35, 1800.0),
        _layer("subballast", 0.200, 4.120, 4.920, 300e6, 0.35, 2200.0),
        _layer("subgrade", 0.500, 4.920, 6.620, 127e6, 0.35, 2100.0),
    ],
}


def default_track(**changes) -> dict:
    """A deep copy of :data:`DEFAULT_TRACK` with top-level keys replaced."""
    d = copy.deepcopy(DEFAULT_TRACK)
    d.update(copy.deepcopy(changes))
    return d


# ---------------------------------------------------------------- validation
def _num(section: str, d: dict, key: str, lo: float = 0.0, hi: float = math.inf, *,
         lo_open: bool = True, default=None) -> float:
    """Fetch ``d[key]`` as a float in (lo, hi] (or [lo, hi]) or raise ValueError."""
    if key not in d or d[key] is None:
        if default is not None:
            return float(default)
        raise ValueError(f"{section}: missing key {key!r}")
    v = d[key]
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{section}.{key} = {v!r} is not a number") from None
    ok = (x > lo if lo_open else x >= lo) and x <= hi and math.isfinite(x)
    if not ok:
        br = "(" if lo_open else "["
        raise ValueError(f"{section}.{key} = {v!r} is outside the allowed range {br}{lo:g}, {hi:g}]")
    return x


def _check_keys(section: str, d: dict, allowed) -> None:
    if not isinstance(d, dict):
        raise ValueError(f"{section} must be a mapping; got {type(d).__name__}")
    unknown = sorted(set(d) - set(allowed))
    if unknown:
        raise ValueError(f"{section}: unknown key(s) {unknown}; allowed keys are {sorted(allowed)}")


def _material(section: str, d: dict) -> Material:
    """The :class:`railvib.material.Material` of a config entry, each value checked with
    its key named (Poisson's ratio in (-1, 0.499])."""
    return Material(_num(section, d, "youngs_modulus_pa"),
                    _num(section, d, "poisson_ratio", -1.0, 0.499, lo_open=True),
                    _num(section, d, "density_kg_m3"))


@dataclass(frozen=True)
class Layer:
    """A trapezoidal prism of the track cross-section (full widths, m)."""

    name: str
    height_m: float
    top_width_m: float
    bottom_width_m: float
    material: Material


@dataclass(frozen=True)
class ElasticInterlayer:
    """Under-sleeper pad or under-ballast mat: zero-thickness springs.

    ``stiffness_n_m`` and ``damping_n_s_m`` are the thesis values (whole sleeper,
    resp. full-width ballast base of a model ``reference_length_m`` long, UBM
    only); the normal stiffness is spread over the
    interface nodes by tributary area; tangential springs get
    ``tangential_stiffness_ratio`` times the normal ones (ASSUMED; the thesis'
    Link11 elements are axial only, which would leave each sleeper free to slide
    along the track as a zero-frequency mechanism).
    """

    stiffness_n_m: float
    damping_n_s_m: float
    thickness_m: float
    tangential_stiffness_ratio: float
    reference_length_m: float | None = None


@dataclass(frozen=True)
class Embankment:
    """Embankment prism under the subgrade (Table 7-12) with its receivers."""

    height_m: float
    top_width_m: float
    bottom_width_m: float
    material: Material
    mesh_size_m: float
    receiver_x_m: tuple
    receiver_y_m: tuple

    @property
    def slope_deg(self) -> float:
        """Slope of the embankment's sides, degrees from the horizontal."""
        return math.degrees(math.atan2(self.height_m, 0.5 * (self.bottom_width_m - self.top_width_m)))


@dataclass(frozen=True)
class TrackSpec:
    """Validated track parameters (SI). Build with :meth:`from_config`."""

    length_m: float
    mesh_size_m: float
    end_condition: str
    rail_profile: str
    rail_area_m2: float
    rail_inertia_m4: float
    rail_material: Material
    rail_x_m: float
    rail_beam: str
    rail_shear_coefficient: float
    pad_stiffness_n_m: float
    pad_damping_n_s_m: float
    pad_thickness_m: float
    sleeper_spacing_m: float
    sleeper_height_m: float
    sleeper_width_m: float
    sleeper_length_m: float
    sleeper_material: Material
    layers: tuple
    embankment: Embankment | None = None
    under_sleeper_pad: ElasticInterlayer | None = None
    under_ballast_mat: ElasticInterlayer | None = None
    config: dict = field(default_factory=dict, compare=False, repr=False)

    # ------------------------------------------------------------ derived
    @property
    def n_sleepers(self) -> int:
        """Number of sleepers on the track length."""
        return sleeper_layout(self.length_m, self.sleeper_spacing_m, self.sleeper_length_m)[0]

    @property
    def sleeper_centres_m(self) -> list:
        """y of each sleeper's centre, m."""
        n, e = sleeper_layout(self.length_m, self.sleeper_spacing_m, self.sleeper_length_m)
        return [e + i * self.sleeper_spacing_m for i in range(n)]

    @property
    def rail_mass_kg_m(self) -> float:
        """Rail mass per metre, kg/m."""
        return self.rail_material.density_kg_m3 * self.rail_area_m2

    @property
    def rail_bending_stiffness_n_m2(self) -> float:
        """Rail bending stiffness E I, N m^2."""
        return self.rail_material.youngs_modulus_pa * self.rail_inertia_m4

    def to_config(self) -> dict:
        """The (completed) config dictionary this spec was built from."""
        return copy.deepcopy(self.config)

    # ------------------------------------------------------------ parsing
    @classmethod
    def from_config(cls, track: "dict | TrackSpec") -> "TrackSpec":
        """Validate a track config dictionary (see :data:`DEFAULT_TRACK`).

        Missing keys take their :data:`DEFAULT_TRACK` value, except that a
        ``layers`` list, if given, must be complete. Raises ``ValueError`` naming
        the key, the value and the allowed range.
        """
        if isinstance(track, TrackSpec):
            return track
        s = "track"
        _check_keys(s, track, DEFAULT_TRACK)
        d = default_track()
        d.update(copy.deepcopy(track))
        length = _num(s, d, "length_m", 0.0, 1e4)
        h = _num(s, d, "mesh_size_m", 0.0, 5.0)
        ends = d["end_condition"]
        if ends not in ("clamped", "sliding"):
            raise ValueError(f"track.end_condition = {ends!r} is not one of ['clamped', 'sliding']")
        prof = d["rail_profile"]
        if prof not in RAIL_PROFILES:
            raise ValueError(f"track.rail_profile = {prof!r} is not one of {sorted(RAIL_PROFILES)}")
        area = RAIL_PROFILES[prof]["area_m2"] if d["rail_area_m2"] is None else _num(s, d, "rail_area_m2", 0.0, 1.0)
        inertia = (RAIL_PROFILES[prof]["inertia_m4"] if d["rail_inertia_m4"] is None
                   else _num(s, d, "rail_inertia_m4", 0.0, 1.0))
        rail_mat = Material(_num(s, d, "rail_youngs_modulus_pa"),
                            _num(s, d, "rail_poisson_ratio", -1.0, 0.499),
                            _num(s, d, "rail_density_kg_m3"))
        beam = str(d["rail_beam"]).lower().replace("_", "-")
        if beam not in ("timoshenko", "euler-bernoulli"):
            raise ValueError(f"track.rail_beam = {d['rail_beam']!r} is not one of ['euler-bernoulli', 'timoshenko']")
        kappa = _num(s, d, "rail_shear_coefficient", 0.0, 1.0)
        sl_w = _num(s, d, "sleeper_width_m", 0.0, 10.0)
        rail_x = _num(s, d, "rail_x_m", 0.0, 0.5 * sl_w, lo_open=True)
        if rail_x >= 0.5 * sl_w:
            raise ValueError(f"track.rail_x_m = {rail_x!r} must lie on the half sleeper (0, {0.5 * sl_w:g})")
        spacing = _num(s, d, "sleeper_spacing_m", 0.0, 10.0)
        sl_len = _num(s, d, "sleeper_length_m", 0.0, spacing)
        if sl_len >= spacing:
            raise ValueError(f"track.sleeper_length_m = {sl_len!r} must be below sleeper_spacing_m = {spacing!r}")
        sleeper_layout(length, spacing, sl_len)  # raises if the spacing does not fit
        sl_mat = Material(_num(s, d, "sleeper_youngs_modulus_pa"),
                          _num(s, d, "sleeper_poisson_ratio", -1.0, 0.499),
                          _num(s, d, "sleeper_density_kg_m3"))
        layers = _parse_layers(d["layers"], sl_w)
        emb = _parse_embankment(d["embankment"], layers[-1], length, h)
        usp = _parse_interlayer("track.under_sleeper_pad", d["under_sleeper_pad"])
        ubm = _parse_interlayer("track.under_ballast_mat", d["under_ballast_mat"], length)
        if ubm is not None and len(layers) < 2:
            raise ValueError("track.under_ballast_mat needs a layer below the ballast (layers has only one entry)")
        return cls(length_m=length, mesh_size_m=h, end_condition=ends, rail_profile=prof, rail_area_m2=area,
                   rail_inertia_m4=inertia, rail_material=rail_mat, rail_x_m=rail_x, rail_beam=beam,
                   rail_shear_coefficient=kappa,
                   pad_stiffness_n_m=_num(s, d, "pad_stiffness_n_m", 0.0, 1e12),
                   pad_damping_n_s_m=_num(s, d, "pad_damping_n_s_m", 0.0, 1e12, lo_open=False),
                   pad_thickness_m=_num(s, d, "pad_thickness_m", 0.0, 1.0, lo_open=False),
                   sleeper_spacing_m=spacing, sleeper_height_m=_num(s, d, "sleeper_height_m", 0.0, 2.0),
                   sleeper_width_m=sl_w, sleeper_length_m=sl_len, sleeper_material=sl_mat,
                   layers=layers, embankment=emb, under_sleeper_pad=usp, under_ballast_mat=ubm, config=d)


def sleeper_layout(length_m: float, spacing_m: float, sleeper_length_m: float) -> tuple[int, float]:
    """Number of sleepers and the first sleeper centre (m) for a track length.

    The sleepers are centred in the model with equal end bays; the distance
    ``e`` from each end to the nearest sleeper centre is s/2 when ``length_m``
    is a multiple of the spacing (the thesis' 77 x 0.65 m = 50.05 m) and is kept
    within [s/4, 3s/4] otherwise, choosing the sleeper count that brings it
    closest to s/2. The track length is set by the ground model (50.05 m), so
    the thesis' 0.60 m and 0.72 m spacings (Sec. 7.3.4) cannot divide it; they
    get 83 sleepers with 0.425 m end bays and 70 with 0.185 m. Raises
    ValueError when no such layout exists (track shorter than about one
    spacing) or a sleeper would reach the clamped end.
    """
    s = spacing_m
    best = None
    for n in (math.floor(length_m / s), math.ceil(length_m / s)):
        if n < 1:
            continue
        e = 0.5 * (length_m - (n - 1) * s)
        if 0.25 * s - 1e-9 <= e <= 0.75 * s + 1e-9 and e - 0.5 * sleeper_length_m > 1e-9:
            if best is None or abs(e - 0.5 * s) < abs(best[1] - 0.5 * s):
                best = (n, e)
    if best is None:
        n = max(1, round(length_m / s))
        raise ValueError(
            f"track.sleeper_spacing_m = {s!r} does not fit track.length_m = {length_m!r}: the end bays "
            f"(track end to the first sleeper centre) must be within [{0.25 * s:g}, {0.75 * s:g}] m; "
            f"use e.g. length_m = {n * s:g} or {(n + 1) * s:g}")
    return best


def _parse_layers(layers, sleeper_width) -> tuple:
    s = "track.layers"
    if not isinstance(layers, (list, tuple)) or not layers:
        raise ValueError(f"{s} must be a non-empty list of layer mappings; got {layers!r}")
    keys = ("name", "height_m", "top_width_m", "bottom_width_m", "youngs_modulus_pa",
            "poisson_ratio", "density_kg_m3")
    out = []
    for i, ly in enumerate(layers):
        si = f"{s}[{i}]"
        _check_keys(si, ly, keys)
        name = str(ly.get("name", f"layer{i}"))
        out.append(Layer(name, _num(si, ly, "height_m", 0.0, 50.0), _num(si, ly, "top_width_m", 0.0, 200.0),
                         _num(si, ly, "bottom_width_m", 0.0, 200.0), _material(si, ly)))
    if out[0].top_width_m < sleeper_width - 1e-9:
        raise ValueError(f"{s}[0].top_width_m = {out[0].top_width_m!r} must be at least "
                         f"sleeper_width_m = {sleeper_width!r} (sleepers rest on the top layer)")
    for i in range(1, len(out)):
        if out[i].top_width_m < out[i - 1].bottom_width_m - 1e-9:
            raise ValueError(f"{s}[{i}].top_width_m = {out[i].top_width_m!r} must be at least the bottom width "
                             f"of the layer above ({out[i - 1].bottom_width_m!r}): no overhangs")
    names = [ly.name for ly in out]
    if len(set(names)) != len(names):
        raise ValueError(f"{s}: layer names must be unique; got {names}")
    return tuple(out)


def _parse_interlayer(s: str, d, length_m: float | None = None) -> ElasticInterlayer | None:
    """USP (``length_m`` None) or UBM (``reference_length_m`` allowed, default 50.05 m)."""
    if d is None:
        return None
    keys = ["stiffness_n_m", "damping_n_s_m", "thickness_m", "tangential_stiffness_ratio"]
    if length_m is not None:
        keys.append("reference_length_m")
    _check_keys(s, d, keys)
    ref = None if length_m is None else _num(s, d, "reference_length_m", 0.0, 1e4, default=50.05)
    return ElasticInterlayer(_num(s, d, "stiffness_n_m", 0.0, 1e16),
                             _num(s, d, "damping_n_s_m", 0.0, 1e12, lo_open=False, default=0.0),
                             _num(s, d, "thickness_m", 0.0, 1.0, lo_open=False, default=0.0),
                             _num(s, d, "tangential_stiffness_ratio", 0.0, 10.0, default=0.3), ref)


def _parse_embankment(d, bottom_layer: Layer, length, h) -> Embankment | None:
    if d is None:
        return None
    s = "track.embankment"
    _check_keys(s, d, EMBANKMENTS["medium"])
    height = _num(s, d, "height_m", 0.0, 50.0)
    top = _num(s, d, "top_width_m", 0.0, 500.0)
    bottom = _num(s, d, "bottom_width_m", 0.0, 500.0)
    if top < bottom_layer.bottom_width_m - 1e-9:
        raise ValueError(f"{s}.top_width_m = {top!r} must be at least the bottom width of layer "
                         f"{bottom_layer.name!r} ({bottom_layer.bottom_width_m!r})")
    if bottom < top:
        raise ValueError(f"{s}.bottom_width_m = {bottom!r} must be at least top_width_m = {top!r}")
    hm = h if d.get("mesh_size_m") is None else _num(s, d, "mesh_size_m", 0.0, 5.0)
    rx = tuple(float(x) for x in (d.get("receiver_x_m") or ()))
    for x in rx:
        if not 0.5 * bottom_layer.bottom_width_m <= x <= 0.5 * bottom:
            raise ValueError(f"{s}.receiver_x_m contains {x!r}, outside the exposed embankment surface "
                             f"[{0.5 * bottom_layer.bottom_width_m:g}, {0.5 * bottom:g}] m")
    ry = d.get("receiver_y_m")
    ry = (0.5 * length,) if ry is None else tuple(float(y) for y in ry)
    for y in ry:
        if not 0.0 <= y <= length:
            raise ValueError(f"{s}.receiver_y_m contains {y!r}, outside [0, {length:g}] m")
    return Embankment(height, top, bottom, _material(s, d), hm, rx, ry)


__all__ = ["DEFAULT_TRACK", "VALIDATION_TRACK", "RAIL_PROFILES", "RAIL_PADS", "UNDER_SLEEPER_PADS",
           "UNDER_BALLAST_MATS", "EMBANKMENTS", "TRACK_STIFFNESS_VARIANTS", "Material", "Layer",
           "ElasticInterlayer", "Embankment", "TrackSpec", "default_track", "sleeper_layout"]
