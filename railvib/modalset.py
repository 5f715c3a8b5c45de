"""The modal sets: undamped (:class:`ModalSet`) and damped (:class:`DampedModalSet`).

A :class:`ModalSet` is the currency between stages: a soil layer's free-free modes,
a coupled ground, a fixed ground, a track model. It holds the modes of the
generalised eigenproblem ``K phi = omega^2 M phi`` on a chosen set of kept DOFs
(the DOFs later stages couple, fix, damp or observe; see :mod:`railvib.soil`).

For symmetric ``K`` the shapes are M-orthonormal, ``Phi^T M Phi = I``. For a
non-symmetric operator (the W-AFDA finite-difference scheme of thesis Sec. 4.4)
the right eigenvectors are not M-orthogonal; then the set also carries the left
eigenvectors ``Psi`` with ``Psi^T M Phi = I`` and ``Psi^T K Phi = diag(omega^2)``.
Displacements are ``Phi eta``; a nodal force ``F`` enters modal coordinates as
``Psi^T F``. ``left_shapes`` defaults to ``shapes`` for symmetric systems.

A :class:`DampedModalSet` holds the complex modes of a viscously damped structure
(thesis Sec. 3.4). Both kinds share :class:`ModalBase`: the kept DOFs' fields and
their checks, the DOF groups, the left shapes, the provenance and health records and
the HDF5 layout.
"""

from __future__ import annotations

import contextlib
import dataclasses
from dataclasses import dataclass, field
from os import PathLike

import numpy as np

from railvib import h5io

__all__ = ["ModalBase", "ModalSet", "DampedModalSet", "TruncationWarning", "SpectrumWarning", "COMPONENT_NAMES"]

COMPONENT_NAMES = ("x", "y", "z")


class TruncationWarning(RuntimeWarning):
    """The retained input band is too close to the requested f_max: truncation biases the result."""


class SpectrumWarning(RuntimeWarning):
    """Complex, negative or nearly defective eigenvalues were found (and dropped or kept as stated)."""


def _as_groups(groups: dict | None) -> dict[str, np.ndarray]:
    return {str(k): np.asarray(v, dtype=np.int64).reshape(-1) for k, v in (groups or {}).items()}


class ModalBase:
    """What every modal-set kind shares (a mixin of the frozen dataclasses below).

    The fields ``shapes`` (ndof, n), ``left_shapes`` (or None: symmetric), ``coords``,
    ``component``, ``groups``, ``mass_kg`` and ``attrs`` (``"provenance"``,
    ``"health"``), their checks, and the HDF5 file of kind :attr:`KIND`: a header,
    the DOF fields (:func:`write_common`) and the datasets of :meth:`_datasets`.
    """

    KIND = ""
    UNITS: dict = {}

    def _checked_shapes(self, n: int, count_name: str, dtype=None) -> tuple[int, np.ndarray, np.ndarray | None]:
        """``ndof``, ``shapes`` and ``left_shapes`` as arrays, checked against ``n`` modes
        (the length of the field ``count_name``); ValueError naming the field."""
        shapes = np.asarray(self.shapes, dtype=dtype)
        if shapes.ndim != 2:
            raise ValueError(f"shapes must be 2-D (ndof, n); got shape {shapes.shape}")
        ndof, n_cols = shapes.shape
        if n_cols != n:
            raise ValueError(f"shapes has {n_cols} columns but {count_name} has {n} entries")
        left = self.left_shapes
        if left is not None:
            left = np.asarray(left, dtype=dtype)
            if left.shape != shapes.shape:
                raise ValueError(f"left_shapes shape {left.shape} differs from shapes {shapes.shape}")
        return ndof, shapes, left

    def _set_checked(self, ndof: int, **fields) -> None:
        """Set the checked ``fields`` and the checked DOF fields and attrs (frozen dataclass)."""
        coords, comp, groups, mass = check_dof_fields(ndof, self.coords, self.component, self.groups,
                                                      self.mass_kg)
        fields.update(coords=coords, component=comp, groups=groups, mass_kg=mass, attrs=dict(self.attrs))
        for name, value in fields.items():
            object.__setattr__(self, name, value)

    # ------------------------------------------------------------------ views
    @property
    def n_modes(self) -> int:
        """Number of modes (of a damped set: stored entries, conjugates not counted)."""
        return self.shapes.shape[1]

    @property
    def ndof(self) -> int:
        """Number of kept DOFs."""
        return self.shapes.shape[0]

    @property
    def left(self) -> np.ndarray:
        """Left shapes (ndof, n): ``left_shapes``, or ``shapes`` if symmetric."""
        return self.shapes if self.left_shapes is None else self.left_shapes

    @property
    def is_symmetric(self) -> bool:
        """True when the set has no left shapes of its own (a symmetric operator)."""
        return self.left_shapes is None

    @property
    def provenance(self) -> dict:
        """The provenance record (``attrs["provenance"]``; empty if none)."""
        return self.attrs.get("provenance", {})

    def derived_attrs(self, provenance: dict, health: dict) -> dict:
        """Attrs for a set derived from this one: these attrs with a new provenance
        record and health figures."""
        return dict(self.attrs, provenance=provenance, health=health)

    def replace(self, **changes):
        """A new set of this kind with the given fields replaced."""
        return dataclasses.replace(self, **changes)

    def group(self, name: str) -> np.ndarray:
        """DOF indices of group ``name``; KeyError lists the known groups."""
        try:
            return self.groups[name]
        except KeyError:
            raise KeyError(f"no DOF group {name!r}; this {self.KIND} has {sorted(self.groups)}") from None

    # ------------------------------------------------------------------ HDF5
    def _datasets(self) -> list:
        """``(name, array or None)`` of the kind's own datasets, in file order (None: not written)."""
        raise NotImplementedError

    def save(self, path: str | PathLike) -> None:
        """Write to HDF5 atomically (temporary name, then rename), kind :attr:`KIND`."""
        with h5io.atomic_h5(path) as h5:
            h5io.write_header(h5, self.KIND, provenance=self.attrs.get("provenance"),
                              health=self.attrs.get("health"), units=self.UNITS)
            h5.attrs["attrs"] = h5io.to_json({k: v for k, v in self.attrs.items()
                                              if k not in ("provenance", "health")})
            write_common(h5, self)
            for name, data in self._datasets():
                if data is not None:
                    h5.create_dataset(name, data=data)

    @classmethod
    @contextlib.contextmanager
    def _open(cls, path: str | PathLike, required: tuple):
        """The open stage file of kind :attr:`KIND` (datasets ``required`` checked) and
        its DOF fields and attrs (:func:`read_common`)."""
        with h5io.open_stage(path, cls.KIND) as h5:
            h5io.require(h5, required)
            yield h5, read_common(h5)


@dataclass(frozen=True, eq=False)
class ModalSet(ModalBase):
    """Undamped modes of a linear structure on its kept DOFs.

    Parameters
    ----------
    freq_hz : ndarray, shape (n,)
        Natural frequencies in Hz, ascending. Rigid-body modes have ``freq_hz``
        of (numerically) zero.
    shapes : ndarray, shape (ndof, n)
        Right eigenvectors (displacement per unit modal coordinate), in m per
        sqrt(kg) units: mass-normalised so that ``left_shapes^T M shapes = I``
        over the full model.
    coords : ndarray, shape (ndof, 3)
        Position of each kept DOF in m (x lateral, y along the track, z downwards
        from the ground surface).
    component : ndarray, shape (ndof,)
        Displacement direction of each DOF: 0, 1, 2 for x, y, z.
    left_shapes : ndarray, shape (ndof, n), optional
        Left eigenvectors for a non-symmetric operator; ``None`` means the system
        is symmetric and the left vectors equal ``shapes``.
    groups : dict of str -> ndarray of int
        Named DOF index sets into the kept DOFs ("face_x0", "interface",
        "receivers", "rail", ...), carried along by later stages.
    mass_kg : ndarray, shape (ndof,), optional
        Lumped nodal mass of each kept DOF in kg (the diagonal of M), where known.
    attrs : dict
        Provenance and health figures (JSON-serialisable), written to HDF5.
    """

    freq_hz: np.ndarray
    shapes: np.ndarray
    coords: np.ndarray
    component: np.ndarray
    left_shapes: np.ndarray | None = None
    groups: dict = field(default_factory=dict)
    mass_kg: np.ndarray | None = None
    attrs: dict = field(default_factory=dict)

    KIND = "ModalSet"

    def __post_init__(self) -> None:
        freq = np.asarray(self.freq_hz, dtype=float).reshape(-1)
        ndof, shapes, left = self._checked_shapes(freq.size, "freq_hz")
        self._set_checked(ndof, freq_hz=freq, shapes=shapes, left_shapes=left)

    # ------------------------------------------------------------------ views
    @property
    def omega_rad_s(self) -> np.ndarray:
        """Natural circular frequencies in rad/s, shape (n,)."""
        return 2.0 * np.pi * self.freq_hz

    def select_modes(self, index) -> "ModalSet":
        """A new ModalSet holding only the modes ``index`` (array of int or bool)."""
        index = np.asarray(index)
        left = None if self.left_shapes is None else self.left_shapes[:, index]
        return self.replace(freq_hz=self.freq_hz[index], shapes=self.shapes[:, index], left_shapes=left)

    def select_dofs(self, index) -> "ModalSet":
        """A new ModalSet on the DOFs ``index`` only (sorted, unique ints; groups keep
        their members among them, renumbered)."""
        index = dof_subset(index, self.ndof)
        fields = dict(coords=self.coords, component=self.component, mass_kg=self.mass_kg, groups=self.groups)
        return self.replace(shapes=self.shapes[index],
                            left_shapes=None if self.left_shapes is None else self.left_shapes[index],
                            **subset_dof_fields(fields, index, self.ndof))

    def below(self, f_max_hz: float) -> "ModalSet":
        """The modes with ``freq_hz <= f_max_hz``."""
        return self.select_modes(self.freq_hz <= f_max_hz)

    # ------------------------------------------------------------------ HDF5
    UNITS = {"freq_hz": "Hz", "shapes": "m/sqrt(kg)", "left_shapes": "m/sqrt(kg)",
             "coords": "m", "component": "0=x,1=y,2=z", "mass_kg": "kg"}

    def _datasets(self) -> list:
        return [("freq_hz", self.freq_hz), ("shapes", self.shapes), ("left_shapes", self.left_shapes)]

    @classmethod
    def load(cls, path: str | PathLike, *, dofs=None, modes: bool = True) -> "ModalSet":
        """Read a ModalSet written by :meth:`save`.

        Parameters
        ----------
        dofs : array of int, optional
            Read these DOFs only (sorted, unique): the rows of the shapes a later
            stage needs, without holding the whole file in memory. Groups are
            renumbered as in :meth:`select_dofs`.
        modes : bool
            ``False`` reads the DOF fields only (a set with no modes): enough to build
            constraint rows or choose ``dofs``.

        Raises
        ------
        railvib.h5io.StageFileError
            For a missing, truncated, foreign or other-kind file.
        """
        with cls._open(path, ("freq_hz", "shapes", "coords", "component")) as (h5, common):
            ndof = h5["shapes"].shape[0]
            if not modes:
                return cls(freq_hz=np.zeros(0), shapes=np.zeros((ndof, 0)), **common)
            rows = None if dofs is None else dof_subset(dofs, ndof)
            return cls(freq_hz=h5["freq_hz"][...], shapes=read_rows(h5["shapes"], rows),
                       left_shapes=read_rows(h5["left_shapes"], rows) if "left_shapes" in h5 else None,
                       **(common if rows is None else subset_dof_fields(common, rows, ndof)))




@dataclass(frozen=True, eq=False)
class DampedModalSet(ModalBase):
    """Damped (complex) modes of a viscously damped structure on its kept DOFs.

    The state-space eigenproblem (thesis Sec. 3.4) ``A psi' + B psi = 0`` with
    ``A = [[0, M], [M, C]]``, ``B = [[-M, 0], [0, K]]`` has eigenvectors
    ``psi = [lambda u; u]`` normalised with the TRANSPOSE, ``psi^T A psi = 1``
    (Eq. 53; for Rayleigh damping ``u_r = phi_r / sqrt(2 i omega_d,r)``, Eq. 100).
    Conjugate pairs are stored once. The impulse response (displacement at i per
    unit impulse at j, m/(N s)) is::

        h_ij(t) = 2 Re sum_r u_ri w_rj exp(lambda_r t)
                  + sum_s phi^J_si psi^J_sj t exp(sigma_s t),        t >= 0,

    with ``w = left_shapes`` (``= shapes`` when symmetric) and the Jordan part below.

    Parameters
    ----------
    eigenvalues : ndarray, shape (n,), complex, 1/s
        ``lambda_r = -zeta_r omega_r + i omega_d,r`` with ``Im >= 0``. Entries with
        ``Im == 0`` are REAL eigenvalues (overdamped modes give two, at
        ``-c/2 +- sqrt(c^2/4 - omega^2)``); each real eigenvalue is a single state
        (it has no conjugate), so it is stored once with its state vector scaled by
        ``1/sqrt(2)``: ``u = u_state / sqrt(2)``. Then the same ``2 Re sum`` holds
        for every entry.
    shapes : ndarray, shape (ndof, n), complex, m sqrt(s/kg)
        Displacement parts ``u*`` of the normalised right state eigenvectors.
    coords, component, groups, mass_kg, attrs
        As in :class:`~railvib.modalset.ModalSet`.
    left_shapes : ndarray, shape (ndof, n), complex, optional
        Displacement parts ``w*`` of the left eigenvectors (non-symmetric
        operator); ``None`` means ``w* = u*``.
    jordan_shapes : ndarray, shape (ndof, n_j), real, m/sqrt(kg), optional
        Modes whose state-space eigenvalue is a double, defective root ``sigma``
        (a 2x2 Jordan block, no eigenvector basis): undamped rigid-body modes
        (omega = 0, no mass-proportional damping: ``sigma = 0``, contribution
        ``phi psi^T t``, the rigid term of Eq. 33) and, exceptionally, critically
        damped modes (``sigma = -omega``, contribution ``phi psi^T t exp(sigma t)``).
    jordan_left_shapes : ndarray, shape (ndof, n_j), optional
        Their left shapes; ``None`` means equal to ``jordan_shapes``.
    jordan_sigma : ndarray, shape (n_j,), 1/s
        The double roots (<= 0).
    """

    eigenvalues: np.ndarray
    shapes: np.ndarray
    coords: np.ndarray
    component: np.ndarray
    left_shapes: np.ndarray | None = None
    jordan_shapes: np.ndarray | None = None
    jordan_left_shapes: np.ndarray | None = None
    jordan_sigma: np.ndarray | None = None
    groups: dict = field(default_factory=dict)
    mass_kg: np.ndarray | None = None
    attrs: dict = field(default_factory=dict)

    KIND = "DampedModalSet"

    def __post_init__(self) -> None:
        lam = np.asarray(self.eigenvalues, dtype=complex).reshape(-1)
        ndof, shapes, left = self._checked_shapes(lam.size, "eigenvalues", dtype=complex)
        if np.any(lam.imag < 0) or not np.all(np.isfinite(lam)):
            raise ValueError("eigenvalues must be finite with Im >= 0 (conjugates are implied)")
        js = np.zeros((ndof, 0)) if self.jordan_shapes is None else np.asarray(self.jordan_shapes, float)
        if js.ndim != 2 or js.shape[0] != ndof:
            raise ValueError(f"jordan_shapes must have shape ({ndof}, n_j); got {js.shape}")
        sig = (np.zeros(js.shape[1]) if self.jordan_sigma is None
               else np.asarray(self.jordan_sigma, float).reshape(-1))
        if sig.size != js.shape[1] or np.any(sig > 0) or not np.all(np.isfinite(sig)):
            raise ValueError(f"jordan_sigma must hold {js.shape[1]} finite values <= 0")
        jl = self.jordan_left_shapes
        if jl is not None:
            jl = np.asarray(jl, float)
            if jl.shape != js.shape:
                raise ValueError(f"jordan_left_shapes shape {jl.shape} differs from {js.shape}")
        if js.shape[1] and (left is None) != (jl is None):
            raise ValueError("jordan_left_shapes must be given exactly when left_shapes is "
                             "(non-symmetric set with Jordan modes)")
        self._set_checked(ndof, eigenvalues=lam, shapes=shapes, left_shapes=left, jordan_shapes=js,
                          jordan_left_shapes=jl, jordan_sigma=sig)

    # ------------------------------------------------------------------ views
    @property
    def n_jordan(self) -> int:
        """Number of Jordan (double-root) modes."""
        return self.jordan_sigma.size

    @property
    def jordan_left(self) -> np.ndarray:
        """Left Jordan shapes (ndof, n_j): ``jordan_left_shapes``, or ``jordan_shapes`` if symmetric."""
        return self.jordan_shapes if self.jordan_left_shapes is None else self.jordan_left_shapes

    @property
    def is_real(self) -> np.ndarray:
        """Boolean mask (n,): entries that are real (overdamped) eigenvalues."""
        return self.eigenvalues.imag == 0.0

    @property
    def natural_freq_hz(self) -> np.ndarray:
        """``|lambda| / 2 pi`` (Hz); the undamped frequency for an oscillatory entry."""
        return np.abs(self.eigenvalues) / (2.0 * np.pi)

    @property
    def damped_freq_hz(self) -> np.ndarray:
        """``Im(lambda) / 2 pi`` (Hz)."""
        return self.eigenvalues.imag / (2.0 * np.pi)

    @property
    def damping_ratio(self) -> np.ndarray:
        """``-Re(lambda) / |lambda|`` for oscillatory entries; NaN for real entries."""
        lam = self.eigenvalues
        with np.errstate(invalid="ignore", divide="ignore"):
            z = -lam.real / np.abs(lam)
        return np.where(self.is_real, np.nan, z)

    # ------------------------------------------------------------------ HDF5
    UNITS = {"eigenvalues": "1/s", "shapes": "m*sqrt(s/kg)", "left_shapes": "m*sqrt(s/kg)",
             "jordan_shapes": "m/sqrt(kg)", "jordan_left_shapes": "m/sqrt(kg)", "jordan_sigma": "1/s",
             "coords": "m", "component": "0=x,1=y,2=z", "mass_kg": "kg"}

    def _datasets(self) -> list:
        return [("eigenvalues", self.eigenvalues), ("shapes", self.shapes), ("left_shapes", self.left_shapes),
                ("jordan_shapes", self.jordan_shapes), ("jordan_sigma", self.jordan_sigma),
                ("jordan_left_shapes", self.jordan_left_shapes)]

    @classmethod
    def load(cls, path: str | PathLike) -> "DampedModalSet":
        """Read a DampedModalSet written by :meth:`save`.

        Raises
        ------
        railvib.h5io.StageFileError
            For a missing, truncated, foreign or other-kind file.
        """
        with cls._open(path, ("eigenvalues", "shapes", "coords", "component", "jordan_shapes",
                              "jordan_sigma")) as (h5, common):
            opt = {k: (h5[k][...] if k in h5 else None) for k in ("left_shapes", "jordan_left_shapes")}
            return cls(eigenvalues=h5["eigenvalues"][...], shapes=h5["shapes"][...],
                       jordan_shapes=h5["jordan_shapes"][...], jordan_sigma=h5["jordan_sigma"][...],
                       **opt, **common)




def read_rows(ds, rows: np.ndarray | None) -> np.ndarray:
    """Rows ``rows`` (sorted, unique; ``None``: all) of a 2-D HDF5 dataset, read in
    contiguous runs (h5py's fancy indexing is slow for thousands of scattered rows)."""
    if rows is None:
        return ds[...]
    out = np.empty((rows.size, ds.shape[1]), dtype=ds.dtype)
    if rows.size == 0:
        return out
    breaks = np.flatnonzero(np.diff(rows) > 1) + 1
    start = 0
    for stop in list(breaks) + [rows.size]:
        out[start:stop] = ds[int(rows[start]):int(rows[stop - 1]) + 1]
        start = stop
    return out


def dof_subset(index, ndof: int) -> np.ndarray:
    """``index`` checked as a sorted set of DOF numbers in [0, ndof)."""
    index = np.asarray(index)
    if index.ndim != 1 or not np.issubdtype(index.dtype, np.integer):
        raise ValueError(f"DOF index must be a 1-D array of int; got shape {index.shape}, dtype {index.dtype}")
    if index.size and (index.min() < 0 or index.max() >= ndof or np.any(np.diff(index) <= 0)):
        raise ValueError(f"DOF index must be sorted, unique and in [0, {ndof}); got {index.size} entries "
                         f"from {index.min()} to {index.max()}")
    return index


def subset_dof_fields(fields: dict, index: np.ndarray, ndof: int) -> dict:
    """The per-DOF fields (coords, component, mass_kg, groups) of ``fields`` on the DOFs
    ``index``; other entries (attrs) unchanged."""
    out = dict(fields, coords=fields["coords"][index], component=fields["component"][index],
               groups=subset_groups(fields["groups"], index, ndof))
    out["mass_kg"] = None if fields["mass_kg"] is None else fields["mass_kg"][index]
    return out


def subset_groups(groups: dict, index: np.ndarray, ndof: int) -> dict:
    """Groups renumbered onto the DOFs ``index`` (members outside it dropped)."""
    new = np.full(ndof, -1, dtype=np.int64)
    new[index] = np.arange(index.size)
    out = {}
    for name, members in groups.items():
        mapped = new[np.asarray(members, dtype=np.int64)]
        out[name] = mapped[mapped >= 0]
    return out


def check_dof_fields(ndof: int, coords, component, groups, mass_kg):
    """Validated (coords, component, groups, mass_kg) of a modal set with ndof kept DOFs.

    Shared by every modal-set kind; raises ValueError naming the offending field.
    """
    coords = np.asarray(coords, dtype=float)
    if coords.shape != (ndof, 3):
        raise ValueError(f"coords must have shape ({ndof}, 3); got {coords.shape}")
    comp = np.asarray(component, dtype=np.int8).reshape(-1)
    if comp.size != ndof or (comp.size and (comp.min() < 0 or comp.max() > 2)):
        raise ValueError(f"component must hold {ndof} values in {{0, 1, 2}}")
    groups = _as_groups(groups)
    for name, idx in groups.items():
        if idx.size and (idx.min() < 0 or idx.max() >= ndof):
            raise ValueError(f"group {name!r} indexes outside 0..{ndof - 1}")
    mass = None if mass_kg is None else np.asarray(mass_kg, dtype=float).reshape(-1)
    if mass is not None and mass.size != ndof:
        raise ValueError(f"mass_kg must have {ndof} entries; got {mass.size}")
    return coords, comp, groups, mass


def write_common(h5, ms) -> None:
    """Datasets shared by every modal-set kind: coords, component, mass, groups."""
    h5.create_dataset("coords", data=ms.coords)
    h5.create_dataset("component", data=ms.component)
    if ms.mass_kg is not None:
        h5.create_dataset("mass_kg", data=ms.mass_kg)
    grp = h5.create_group("groups")
    for name, idx in ms.groups.items():
        grp.create_dataset(name, data=idx)


def read_common(h5) -> dict:
    """Inverse of :func:`write_common`, plus the attrs dict (provenance, health)."""
    attrs = h5io.read_json_attr(h5, "attrs")
    attrs["provenance"] = h5io.read_json_attr(h5, "provenance")
    attrs["health"] = h5io.read_json_attr(h5, "health")
    return dict(coords=h5["coords"][...], component=h5["component"][...],
                mass_kg=h5["mass_kg"][...] if "mass_kg" in h5 else None,
                groups={k: v[...] for k, v in h5["groups"].items()} if "groups" in h5 else {},
                attrs=attrs)
