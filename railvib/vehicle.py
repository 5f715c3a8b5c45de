"""Train database and the per-axle 3-DOF half vehicle model of thesis Sec. 5.1.

The database (``railvib/data/trains.yaml``, package data) holds the vehicle tables of
the thesis (Table 6-4 Thalys, 7-4 Eurostar, 7-5 freight, 7-6 ICE, 7-7 T2000 tram) and
the axle layouts of docs/train_and_rail.md "Train layouts" (Figures 6-1 and 7-3 to 7-6 are
missing from the thesis; every assumed number is marked in the YAML comments).
:func:`train` turns one entry into a :class:`Train`.

From table rows to one model per axle (documented choices)
----------------------------------------------------------
The tables give, per car type: the mass of one car body ``m_c``, one bogie ``m_b``,
one wheelset ``m_w``, the primary suspension ``k1, c1`` of one wheelset and the
secondary suspension ``k2, c2`` of one bogie (docs/train_and_rail.md "Vehicle tables"; the thesis does not say
per what the suspension is given -- the per-wheelset / per-bogie reading is an
assumption carried by the YAML key names). The model of Eq. (215) is a chain
car body - k2, c2 - bogie - k1, c1 - wheel for every axle:

- each car body is spread equally over the bogies that carry it (two, or one for a
  module resting on a single bogie); a Jacobs bogie carries two half bodies;
- each bogie's frame, its carried body mass and its secondary suspension are spread
  equally over its axles (two): per axle ``m_c,axle = sum(m_c / n_supports) / 2``,
  ``m_b,axle = m_b / 2``, ``k2,axle = k2 / 2``, ``c2,axle = c2 / 2``;
- each wheelset keeps its own mass and primary suspension: ``m_w``, ``k1``, ``c1``;
- half model (one rail, symmetry plane x = 0): every mass, stiffness and damping is
  halved. Frequencies and damping ratios are unchanged; the half axle carries half
  the static load ``W/2`` on one rail, and its receptance is twice the whole axle's.

So the sum of the half-axle static loads is half the train weight, and the sum of
the whole-axle loads reproduces Table 7-8 (tested).

Sign convention: z positive downwards (as the ground model); gravity acts in +z
with ``g = 9.81 m/s^2`` (:data:`G_M_S2`). Axle positions are distances *behind* the
first axle: the first axle at 0 m, the others at positive distances, so an axle at
``p`` is at ``y = y_front - p`` when the train runs towards +y.

Modes and impulse response (thesis Eqs. 33, 111-125, 217)
--------------------------------------------------------
The free chain has one rigid-body mode (uniform shape, zero frequency); the thesis
insists its contribution ``phi_0i phi_0j t`` (Eq. 33) be kept. The suspension is
not proportionally damped, so the two flexible modes are solved as damped complex
modes in state space (Sec. 3.4), on the undamped flexible modal coordinates
(``C 1 = K 1 = 0`` makes the rigid mode decouple exactly). With complex modes
``u_r``, normalised ``u_r^T (2 lambda_r M + C) u_r = 1`` (transpose, not conjugate),
the displacement impulse response is
``h_ij(t) = phi_0i phi_0j t + Re sum_r u_ri u_rj exp(lambda_r t)`` for t >= 0,
the sum over all four flexible state-space modes (complex pairs or, if overdamped,
real ones). ``damped=False`` gives the undamped Eq. (33) instead.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources

import numpy as np
import scipy.linalg
import yaml

__all__ = [
    "G_M_S2",
    "DOF_NAMES",
    "AxleModel",
    "VehicleModes",
    "Train",
    "available_trains",
    "train",
    "wheel_impulse_response",
]

G_M_S2 = 9.81
"""Gravitational acceleration used for static loads, m/s^2."""

DOF_NAMES = ("car_body", "bogie", "wheel")
"""Order of the 3 DOFs of :class:`AxleModel` (thesis Eq. 215)."""

_ROW_KEYS = ("car_body_mass_kg", "bogie_mass_kg", "wheelset_mass_kg",
             "k1_n_m_per_wheelset", "c1_n_s_m_per_wheelset",
             "k2_n_m_per_bogie", "c2_n_s_m_per_bogie")


def _frozen(a, dtype=float) -> np.ndarray:
    arr = np.array(a, dtype=dtype)
    arr.setflags(write=False)
    return arr


# ---------------------------------------------------------------- one axle
@dataclass(frozen=True, eq=False)
class VehicleModes:
    """Modes of one axle's 3-DOF chain (DOF order :data:`DOF_NAMES`).

    Attributes
    ----------
    freq_hz : ndarray, shape (3,)
        Undamped natural frequencies in Hz, ascending; ``freq_hz[0] == 0`` is the
        rigid-body mode.
    shapes : ndarray, shape (3, 3)
        Mass-normalised undamped mode shapes in columns, m/sqrt(kg):
        ``shapes.T @ M @ shapes = I``; column 0 is the rigid mode
        ``[1, 1, 1] / sqrt(m_total)``.
    eigenvalues_rad_s : ndarray of complex, shape (4,)
        State-space eigenvalues ``lambda_r`` (1/s) of the damped flexible modes.
    damped_shapes : ndarray of complex, shape (3, 4)
        Displacement parts ``u_r`` of the damped modes, normalised
        ``u_r^T (2 lambda_r M + C) u_r = 1``; unit m/sqrt(N s).
    """

    freq_hz: np.ndarray
    shapes: np.ndarray
    eigenvalues_rad_s: np.ndarray
    damped_shapes: np.ndarray

    n_rigid: int = 1

    @property
    def damping_ratio(self) -> np.ndarray:
        """Damping ratios ``-Re(lambda)/|lambda|`` of the damped modes, shape (4,)."""
        lam = self.eigenvalues_rad_s
        return -lam.real / np.abs(lam)

    def impulse_response(self, i: int, j: int, t_s, damped: bool = True) -> np.ndarray:
        """Displacement of DOF ``i`` per unit impulse at DOF ``j``, m/(N s).

        Parameters
        ----------
        i, j : int
            DOF indices (0 car body, 1 bogie, 2 wheel).
        t_s : array_like
            Times in s; the response is 0 for ``t < 0``.
        damped : bool
            True: damped complex modes plus the rigid mode (exact for the model).
            False: undamped Eq. (33), ``phi_0i phi_0j t + sum phi_ri phi_rj sin(w t)/w``.
        """
        t = np.asarray(t_s, dtype=float)
        tp = np.maximum(t, 0.0)
        phi = self.shapes
        h = phi[i, 0] * phi[j, 0] * tp
        if damped:
            u = self.damped_shapes
            lam = self.eigenvalues_rad_s
            h = h + np.real(np.exp(np.multiply.outer(tp, lam)) @ (u[i] * u[j]))
        else:
            w = 2.0 * np.pi * self.freq_hz[1:]
            h = h + (np.sin(np.multiply.outer(tp, w)) / w) @ (phi[i, 1:] * phi[j, 1:])
        return np.where(t >= 0.0, h, 0.0)


@dataclass(frozen=True)
class AxleModel:
    """Half-model (one rail) 3-DOF chain of one axle, thesis Eq. (215) / Fig. 5-1.

    All values are for the half model: half of the axle's share of car body and bogie,
    half a wheelset, half of its suspension.

    Attributes
    ----------
    car_body_mass_kg, bogie_mass_kg, wheel_mass_kg : float
        Lumped masses ``m_c, m_b, m_w`` in kg.
    k1_n_m, c1_n_s_m : float
        Primary suspension (bogie - wheel) in N/m and N s/m.
    k2_n_m, c2_n_s_m : float
        Secondary suspension (car body - bogie) in N/m and N s/m.
    """

    car_body_mass_kg: float
    bogie_mass_kg: float
    wheel_mass_kg: float
    k1_n_m: float
    c1_n_s_m: float
    k2_n_m: float
    c2_n_s_m: float

    def __post_init__(self) -> None:
        for name in ("car_body_mass_kg", "bogie_mass_kg", "wheel_mass_kg", "k1_n_m", "k2_n_m"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0.0:
                raise ValueError(f"{name} must be positive; got {value!r}")
        for name in ("c1_n_s_m", "c2_n_s_m"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0.0:
                raise ValueError(f"{name} must be >= 0; got {value!r}")

    @property
    def total_mass_kg(self) -> float:
        """Sum of the car-body, bogie and wheel masses, kg."""
        return self.car_body_mass_kg + self.bogie_mass_kg + self.wheel_mass_kg

    @property
    def static_load_n(self) -> float:
        """Static load of the half axle on its rail, ``W = (m_w + m_b + m_c) g`` (Eq. 219), N."""
        return self.total_mass_kg * G_M_S2

    def mass_matrix(self) -> np.ndarray:
        """``diag(m_c, m_b, m_w)`` in kg, shape (3, 3)."""
        return np.diag([self.car_body_mass_kg, self.bogie_mass_kg, self.wheel_mass_kg])

    @staticmethod
    def _chain(lower: float, upper: float) -> np.ndarray:
        # upper element between car body (0) and bogie (1), lower between bogie and wheel (2)
        return np.array([[upper, -upper, 0.0],
                         [-upper, upper + lower, -lower],
                         [0.0, -lower, lower]])

    def damping_matrix(self) -> np.ndarray:
        """Viscous damping matrix of Eq. (215) in N s/m, shape (3, 3)."""
        return self._chain(self.c1_n_s_m, self.c2_n_s_m)

    def stiffness_matrix(self) -> np.ndarray:
        """Stiffness matrix of Eq. (215) in N/m, shape (3, 3)."""
        return self._chain(self.k1_n_m, self.k2_n_m)

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(M, C, K)`` of Eq. (215), each (3, 3), DOF order :data:`DOF_NAMES`."""
        return self.mass_matrix(), self.damping_matrix(), self.stiffness_matrix()

    def modes(self) -> VehicleModes:
        """Undamped modes incl. the rigid mode, and damped flexible modes (cached)."""
        return _axle_modes(self)

    def wheel_impulse_response(self, t_s, damped: bool = True) -> np.ndarray:
        """Wheel displacement per unit impulse at the wheel, m/(N s); see :func:`wheel_impulse_response`."""
        return self.modes().impulse_response(2, 2, t_s, damped=damped)


@lru_cache(maxsize=256)
def _axle_modes(axle: AxleModel) -> VehicleModes:
    m, c, k = axle.matrices()
    w2, phi = scipy.linalg.eigh(k, m)
    # exact rigid mode (K 1 = 0); the flexible shapes are M-orthogonal to it
    phi[:, 0] = 1.0 / np.sqrt(axle.total_mass_kg)
    w2[0] = 0.0
    phi_f = phi[:, 1:]
    for r in range(phi_f.shape[1]):  # deterministic sign: wheel component >= 0
        if phi_f[2, r] < 0.0:
            phi_f[:, r] *= -1.0
    phi[:, 1:] = phi_f
    freq = np.sqrt(np.maximum(w2, 0.0)) / (2.0 * np.pi)
    # damped flexible modes in undamped modal coordinates q: q'' + Cq q' + Kq q = Phi_f^T F
    kq = np.diag(w2[1:])
    cq = phi_f.T @ c @ phi_f
    nf = kq.shape[0]
    a = np.block([[np.zeros((nf, nf)), np.eye(nf)], [-kq, -cq]])
    lam, vec = scipy.linalg.eig(a)
    x = vec[:nf, :]
    norm = np.einsum("ir,ir->r", x, x) * 2.0 * lam + np.einsum("ir,ij,jr->r", x, cq, x)
    x = x / np.sqrt(norm)
    order = np.lexsort((lam.imag, np.abs(lam)))
    lam, x = lam[order], x[:, order]
    u = phi_f @ x
    return VehicleModes(freq_hz=_frozen(freq), shapes=_frozen(phi),
                        eigenvalues_rad_s=_frozen(lam, complex), damped_shapes=_frozen(u, complex))


def wheel_impulse_response(axle: AxleModel, t_s, damped: bool = True) -> np.ndarray:
    """Wheel displacement per unit impulse applied at the wheel, m/(N s).

    ``h_ww(t)`` of the free 3-DOF chain from its modal parameters (module docstring):
    rigid-mode term ``t / m_total`` plus the damped flexible modes. It is the
    response used with the contact force in the convolution of thesis Sec. 5.1.

    Parameters
    ----------
    axle : AxleModel
        Half-model axle (e.g. ``train("thalys").axles[0]``).
    t_s : array_like
        Times in s (0 for ``t < 0``).
    damped : bool
        False gives the undamped modal sum of Eq. (33).

    Returns
    -------
    ndarray, same shape as ``t_s``
        Displacement per impulse (positive along the impulse, z down), m/(N s).
    """
    return axle.wheel_impulse_response(t_s, damped=damped)


# ---------------------------------------------------------------- the train
@dataclass(frozen=True, eq=False)
class Train:
    """A train: axle layout, static loads and one half-model 3-DOF chain per axle.

    Attributes
    ----------
    name : str
        Database key (``"thalys"``, ...).
    description : str
        Human-readable description.
    axle_positions_m : ndarray, shape (n_axles,)
        Distance of each axle behind the first axle, m: 0 for the first axle, then
        positive and non-decreasing (running order).
    axle_loads_n : ndarray, shape (n_axles,)
        Static load of each whole axle (both rails) in N, ``g = 9.81 m/s^2``.
    axles : tuple of AxleModel, length n_axles
        Half-model (one rail) 3-DOF chain of each axle.
    length_m : float
        Train length over the car bodies, m.
    first_axle_from_front_m : float
        Distance from the train's front end to its first axle, m.
    sources : tuple of str
        Where the data came from.
    """

    name: str
    description: str
    axle_positions_m: np.ndarray
    axle_loads_n: np.ndarray
    axles: tuple = field(repr=False)
    length_m: float
    first_axle_from_front_m: float
    sources: tuple = field(default_factory=tuple)

    def __post_init__(self) -> None:
        pos = _frozen(self.axle_positions_m)
        loads = _frozen(self.axle_loads_n)
        if pos.ndim != 1 or loads.shape != pos.shape or len(self.axles) != pos.size:
            raise ValueError("axle_positions_m, axle_loads_n and axles must have one entry per axle")
        if pos.size and (abs(pos[0]) > 1e-12 or np.any(np.diff(pos) < 0.0)):
            raise ValueError("axle_positions_m must start at 0 and be non-decreasing")
        object.__setattr__(self, "axle_positions_m", pos)
        object.__setattr__(self, "axle_loads_n", loads)
        object.__setattr__(self, "axles", tuple(self.axles))
        object.__setattr__(self, "sources", tuple(self.sources))

    @property
    def n_axles(self) -> int:
        """Number of axles."""
        return self.axle_positions_m.size

    @property
    def weight_n(self) -> float:
        """Total static weight of the train in N (Table 7-8 "Weight")."""
        return float(self.axle_loads_n.sum())

    @property
    def mean_axle_load_n(self) -> float:
        """Average whole-axle load in N (Table 7-8 "Average axle load")."""
        return self.weight_n / self.n_axles

    @property
    def wheel_loads_n(self) -> np.ndarray:
        """Static load of each half axle on its rail (half model), N, shape (n_axles,)."""
        return _frozen([a.static_load_n for a in self.axles])

    def axle_table(self) -> dict[str, np.ndarray]:
        """Half-model parameters of every axle as arrays of shape (n_axles,).

        Keys: ``car_body_mass_kg``, ``bogie_mass_kg``, ``wheel_mass_kg``, ``k1_n_m``,
        ``c1_n_s_m``, ``k2_n_m``, ``c2_n_s_m`` (the :class:`AxleModel` fields).
        """
        names = [f.name for f in dataclasses.fields(AxleModel)]
        return {n: _frozen([getattr(a, n) for a in self.axles]) for n in names}

    def _axle(self, axle: int) -> AxleModel:
        n = self.n_axles
        if not -n <= int(axle) < n:
            raise IndexError(f"axle index {axle} out of range for {self.name!r} with {n} axles")
        return self.axles[int(axle)]

    def matrices(self, axle: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(M, C, K)`` (3x3 each, kg, N s/m, N/m) of half-model axle ``axle``."""
        return self._axle(axle).matrices()

    def modes(self, axle: int) -> VehicleModes:
        """Modal parameters (incl. the rigid mode) of half-model axle ``axle``."""
        return self._axle(axle).modes()

    def wheel_impulse_response(self, axle: int, t_s, damped: bool = True) -> np.ndarray:
        """Wheel displacement per unit impulse at the wheel of axle ``axle``, m/(N s)."""
        return self._axle(axle).wheel_impulse_response(t_s, damped=damped)


# ---------------------------------------------------------------- database
@lru_cache(maxsize=1)
def _database() -> dict:
    text = resources.files("railvib").joinpath("data/trains.yaml").read_text(encoding="utf-8")
    db = yaml.safe_load(text)
    if db.get("schema_version") != 1:
        raise ValueError(f"trains.yaml: unsupported schema_version {db.get('schema_version')!r}")
    return db["trains"]


def available_trains() -> tuple[str, ...]:
    """Names known to :func:`train`."""
    return tuple(_database())


def _row(entry: dict, name: str, type_name: str) -> dict:
    try:
        row = entry["car_types"][type_name]
    except KeyError:
        raise ValueError(f"trains.yaml[{name}]: unknown car type {type_name!r}") from None
    missing = [k for k in _ROW_KEYS if k not in row]
    if missing:
        raise ValueError(f"trains.yaml[{name}].car_types.{type_name} lacks {missing}")
    return {k: float(row[k]) for k in _ROW_KEYS}


def _build(name: str, entry: dict) -> Train:
    bogies = entry["bogies"]
    bodies = entry["bodies"]
    n_b = len(bogies)
    carried = np.zeros(n_b)  # car-body mass carried by each bogie, kg (whole train width)
    front = -float(entry["first_axle_from_front_m"])
    x = front
    for ib, body in enumerate(bodies):
        row = _row(entry, name, body["type"])
        support = list(body["bogies"])
        length = float(body["length_m"])
        if not support:
            raise ValueError(f"trains.yaml[{name}]: body {ib} rests on no bogie")
        for j in support:
            if not 0 <= j < n_b:
                raise ValueError(f"trains.yaml[{name}]: body {ib} refers to bogie {j} (have {n_b})")
            c = float(bogies[j]["centre_m"])
            if not x - 1e-6 <= c <= x + length + 1e-6:
                raise ValueError(f"trains.yaml[{name}]: bogie {j} at {c} m lies outside body {ib} "
                                 f"({x:.3f} .. {x + length:.3f} m)")
            carried[j] += row["car_body_mass_kg"] / len(support)
        x += length
    length_m = x - front

    positions, loads, axles = [], [], []
    for j, bogie in enumerate(bogies):
        if carried[j] <= 0.0:
            raise ValueError(f"trains.yaml[{name}]: bogie {j} carries no car body")
        brow = _row(entry, name, bogie["type"])
        axle_types = bogie.get("axle_types", [bogie["type"]] * 2)
        n_ax = len(axle_types)
        centre, wb = float(bogie["centre_m"]), float(bogie["wheelbase_m"])
        offsets = np.linspace(-wb / 2.0, wb / 2.0, n_ax) if n_ax > 1 else np.zeros(1)
        for off, at in zip(offsets, axle_types):
            arow = _row(entry, name, at)
            m_c = carried[j] / n_ax
            m_b = brow["bogie_mass_kg"] / n_ax
            m_w = arow["wheelset_mass_kg"]
            positions.append(centre + off)
            loads.append((m_c + m_b + m_w) * G_M_S2)
            axles.append(AxleModel(  # half model: halve everything (one rail)
                car_body_mass_kg=m_c / 2.0, bogie_mass_kg=m_b / 2.0, wheel_mass_kg=m_w / 2.0,
                k1_n_m=arow["k1_n_m_per_wheelset"] / 2.0,
                c1_n_s_m=arow["c1_n_s_m_per_wheelset"] / 2.0,
                k2_n_m=brow["k2_n_m_per_bogie"] / n_ax / 2.0,
                c2_n_s_m=brow["c2_n_s_m_per_bogie"] / n_ax / 2.0))
    pos = np.asarray(positions)
    if abs(pos[0]) > 1e-9:
        raise ValueError(f"trains.yaml[{name}]: the first axle must be at 0 m; got {pos[0]}")
    if np.any(np.diff(pos) < 0.0):
        raise ValueError(f"trains.yaml[{name}]: bogies are not in running order")
    return Train(name=name, description=str(entry.get("description", "")),
                 axle_positions_m=np.round(pos, 9), axle_loads_n=np.asarray(loads),
                 axles=tuple(axles), length_m=float(round(length_m, 9)),
                 first_axle_from_front_m=-front, sources=tuple(entry.get("sources", ())))


@lru_cache(maxsize=None)
def _train(key: str) -> Train:
    return _build(key, _database()[key])


def train(name: str) -> Train:
    """The train ``name`` of the database (thesis Tables 6-4, 7-4 to 7-7).

    Parameters
    ----------
    name : str
        One of ``"thalys"``, ``"eurostar"``, ``"ice"``, ``"freight"``, ``"tram"``
        (case-insensitive).

    Returns
    -------
    Train

    Raises
    ------
    ValueError
        For an unknown name; the message lists the known ones.
    """
    db = _database()
    key = str(name).strip().lower()
    if key not in db:
        raise ValueError(f"unknown train {name!r}; known trains: {', '.join(db)}")
    return _train(key)
