"""The undamped modal set: natural frequencies and mass-normalised mode shapes.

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
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from os import PathLike

import numpy as np

from railvib import h5io

COMPONENT_NAMES = ("x", "y", "z")


def _as_groups(groups: dict | None) -> dict[str, np.ndarray]:
    return {str(k): np.asarray(v, dtype=np.int64).reshape(-1) for k, v in (groups or {}).items()}


@dataclass(frozen=True, eq=False)
class ModalSet:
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

    def __post_init__(self) -> None:
        freq = np.asarray(self.freq_hz, dtype=float).reshape(-1)
        shapes = np.asarray(self.shapes)
        if shapes.ndim != 2:
            raise ValueError(f"shapes must be 2-D (ndof, n); got shape {shapes.shape}")
        ndof, n = shapes.shape
        if n != freq.size:
            raise ValueError(f"shapes has {n} columns but freq_hz has {freq.size} entries")
        left = self.left_shapes
        if left is not None:
            left = np.asarray(left)
            if left.shape != shapes.shape:
                raise ValueError(f"left_shapes shape {left.shape} differs from shapes {shapes.shape}")
        coords, comp, groups, mass = check_dof_fields(ndof, self.coords, self.component, self.groups,
                                                      self.mass_kg)
        for name, value in (("freq_hz", freq), ("shapes", shapes), ("coords", coords),
                            ("component", comp), ("left_shapes", left), ("groups", groups),
                            ("mass_kg", mass), ("attrs", dict(self.attrs))):
            object.__setattr__(self, name, value)

    # ------------------------------------------------------------------ views
    @property
    def n_modes(self) -> int:
        return self.freq_hz.size

    @property
    def ndof(self) -> int:
        return self.shapes.shape[0]

    @property
    def omega_rad_s(self) -> np.ndarray:
        """Natural circular frequencies in rad/s, shape (n,)."""
        return 2.0 * np.pi * self.freq_hz

    @property
    def left(self) -> np.ndarray:
        """Left eigenvectors (ndof, n): ``left_shapes`` or ``shapes`` if symmetric."""
        return self.shapes if self.left_shapes is None else self.left_shapes

    @property
    def is_symmetric(self) -> bool:
        return self.left_shapes is None

    def replace(self, **changes) -> "ModalSet":
        """A new ModalSet with the given fields replaced."""
        return dataclasses.replace(self, **changes)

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

    def group(self, name: str) -> np.ndarray:
        """DOF indices of group ``name``; KeyError lists the known groups."""
        try:
            return self.groups[name]
        except KeyError:
            raise KeyError(f"no DOF group {name!r}; this ModalSet has {sorted(self.groups)}") from None

    # ------------------------------------------------------------------ HDF5
    UNITS = {"freq_hz": "Hz", "shapes": "m/sqrt(kg)", "left_shapes": "m/sqrt(kg)",
             "coords": "m", "component": "0=x,1=y,2=z", "mass_kg": "kg"}

    def save(self, path: str | PathLike) -> None:
        """Write to HDF5 atomically (temporary name, then rename)."""
        with h5io.atomic_h5(path) as h5:
            h5io.write_header(h5, "ModalSet", provenance=self.attrs.get("provenance"),
                              health=self.attrs.get("health"), units=self.UNITS)
            h5.attrs["attrs"] = h5io.to_json({k: v for k, v in self.attrs.items()
                                              if k not in ("provenance", "health")})
            write_common(h5, self)
            h5.create_dataset("freq_hz", data=self.freq_hz)
            h5.create_dataset("shapes", data=self.shapes)
            if self.left_shapes is not None:
                h5.create_dataset("left_shapes", data=self.left_shapes)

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
        with h5io.open_stage(path, "ModalSet") as h5:
            h5io.require(h5, ("freq_hz", "shapes", "coords", "component"))
            common = read_common(h5)
            ndof = h5["shapes"].shape[0]
            if not modes:
                return cls(freq_hz=np.zeros(0), shapes=np.zeros((ndof, 0)), **common)
            rows = None if dofs is None else dof_subset(dofs, ndof)
            return cls(freq_hz=h5["freq_hz"][...], shapes=read_rows(h5["shapes"], rows),
                       left_shapes=read_rows(h5["left_shapes"], rows) if "left_shapes" in h5 else None,
                       **(common if rows is None else subset_dof_fields(common, rows, ndof)))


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
