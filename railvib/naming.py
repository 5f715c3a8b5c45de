"""Stage-file names that depend only on what changes a result.

The layer eigen-analysis is keyed by its geometry, mesh, material and band, so that
every study and every stage that needs the same layer reuses one file, and a study
that only scales a layer's material (Sec. 3.11) reuses the base analysis. Names are
readable and derived from the :class:`LayerSpec` (:func:`layer_id`), never parsed back:
the workflow keeps each id's spec and passes its numbers to the stage.
:func:`code_digest` keys a stage by the library code it runs, so that editing a
comment or a docstring reruns nothing while any change to the code does.

This module is imported while Snakemake parses the workflow: standard library only.
"""

from __future__ import annotations

import ast
import hashlib
from dataclasses import asdict, dataclass
from pathlib import Path

from railvib.material import Material


def fmt(value: float) -> str:
    """Shortest decimal text that reads back to the same float (``repr``), no exponent
    for ordinary magnitudes: 0.65 -> '0.65', 2e8 -> '200000000', 1.5e-4 -> '0.00015'."""
    value = float(value)
    if value == int(value) and abs(value) < 1e15:
        return str(int(value))
    text = repr(value)
    if "e" in text:
        text = format(value, ".17f").rstrip("0")
        assert float(text) == value
    return text


@dataclass(frozen=True)
class LayerSpec:
    """One homogeneous layer eigen-analysis (the inputs of ``railvib.soil.layer_modes``).

    Parameters
    ----------
    size_m : (lx, ly, lz), m
    spacing_m : (hx, hy, hz), m (requested; the nearest cell counts are used)
    youngs_modulus_pa : Pa
    poisson_ratio : -
    density_kg_m3 : kg/m^3
    f_max_hz : Hz
    """

    size_m: tuple
    spacing_m: tuple
    youngs_modulus_pa: float
    poisson_ratio: float
    density_kg_m3: float
    f_max_hz: float
    constraint_spacing_m: float | None = None
    """Lattice spacing (m) of the residual-flexibility enrichment (railvib.enrich);
    None for plain band modes; 0 for every point of the faces the ground chain
    constrains (:data:`ENRICHED_FACES_ALL_POINTS`)."""
    fd_scheme: str = "w-afda"
    """Finite-difference scheme (railvib.fdgrid.SCHEMES); the id carries ``_sbp4`` for
    the SBP scheme and nothing for W-AFDA (the ids of earlier stage files)."""
    held: bool = False
    """The ground's fixed ends and symmetry plane held at every point in the layer's FD
    problem (railvib.soil.HELD_FACES; sbp4 only); the id carries ``_held``."""
    held_x0: bool = True
    """With ``held``: whether u_x on the block's face x = 0 is held too (the symmetry
    plane). False for a block that does not reach the symmetry plane (the outer layer-1
    block beside a trench, Sec. 8.3: only its ends held, railvib.soil.HELD_ENDS); the id
    then carries ``_heldy``."""

    @property
    def held_faces(self) -> dict:
        """The held faces as face -> components (the ``held`` argument of
        railvib.soil.layer_modes); {} when not held."""
        if not self.held:
            return {}
        faces = {"face_y0": (0, 1, 2), "face_y1": (0, 1, 2)}
        if self.held_x0:
            faces["face_x0"] = (0,)
        return faces

    @property
    def every_face_point(self) -> bool:
        """Enrichment (and so coupling and fixing) at every face point."""
        return self.constraint_spacing_m == 0

    @property
    def load_faces(self):
        """Faces an every-point enrichment loads (:data:`ENRICHED_FACES_HELD` for a held
        layer, else :data:`ENRICHED_FACES_ALL_POINTS`); None for a lattice one (all)."""
        if not self.every_face_point:
            return None
        return ENRICHED_FACES_HELD if self.held else ENRICHED_FACES_ALL_POINTS

    def __post_init__(self):
        # plain floats (the config may give ints): the spec's dict, and so each stage's
        # section hash, does not depend on how a number was written
        object.__setattr__(self, "size_m", tuple(float(v) for v in self.size_m))
        object.__setattr__(self, "spacing_m", tuple(float(v) for v in self.spacing_m))
        for name in ("youngs_modulus_pa", "poisson_ratio", "density_kg_m3", "f_max_hz"):
            object.__setattr__(self, name, float(getattr(self, name)))
        if self.constraint_spacing_m is not None:
            object.__setattr__(self, "constraint_spacing_m", float(self.constraint_spacing_m))

    @property
    def material(self) -> Material:
        """The layer's :class:`railvib.material.Material` (checked)."""
        return Material(self.youngs_modulus_pa, self.poisson_ratio, self.density_kg_m3)

    def as_dict(self) -> dict:
        """The spec as a plain dict (tuples as lists)."""
        d = asdict(self)
        d["size_m"] = list(self.size_m)
        d["spacing_m"] = list(self.spacing_m)
        return d


_NUM = r"[0-9]+(?:\.[0-9]+)?"
LAYER_ID_RE = (rf"L{_NUM}x{_NUM}x{_NUM}_h{_NUM}x{_NUM}x{_NUM}_E{_NUM}_nu{_NUM}_rho{_NUM}_f{_NUM}(?:_c{_NUM})?"
               rf"(?:_sbp4)?(?:_heldy?)?")
"""Regular expression of a layer id (a Snakemake wildcard constraint)."""
ENRICHED_FACES_ALL_POINTS = ("face_z0", "face_z1", "face_y0", "face_y1", "face_x0")
"""Faces loaded by an every-point enrichment of a free layer: the interfaces, the fixed
ends and the symmetry plane (not the far side x = L_x, which gets dampers, not
constraints)."""
ENRICHED_FACES_HELD = ("face_z0", "face_z1")
"""Faces loaded by an every-point enrichment of a held layer: the interfaces (the top
one is the ground surface); the ends and the symmetry plane are held, not loaded."""


def layer_id(spec: LayerSpec) -> str:
    """File stem of a layer analysis: ``L25x50.05x3_h0.65x0.65x0.375_E150000000_nu0.3_rho2000_f100``."""
    size = "x".join(fmt(v) for v in spec.size_m)
    spacing = "x".join(fmt(v) for v in spec.spacing_m)
    enrich = "" if spec.constraint_spacing_m is None else f"_c{fmt(spec.constraint_spacing_m)}"
    if spec.fd_scheme not in ("w-afda", "sbp4"):
        raise ValueError(f"fd_scheme must be 'sbp4' or 'w-afda'; got {spec.fd_scheme!r}")
    scheme = "_sbp4" if spec.fd_scheme == "sbp4" else ""
    if spec.held and spec.fd_scheme != "sbp4":
        raise ValueError("held faces need fd_scheme 'sbp4' (the W-AFDA grid has no tangential face DOFs)")
    held = ("_held" if spec.held_x0 else "_heldy") if spec.held else ""
    return (f"L{size}_h{spacing}_E{fmt(spec.youngs_modulus_pa)}_nu{fmt(spec.poisson_ratio)}"
            f"_rho{fmt(spec.density_kg_m3)}_f{fmt(spec.f_max_hz)}{enrich}{scheme}{held}")


def _without_docstrings(tree: ast.AST) -> ast.AST:
    """``tree`` with the docstrings of its module, classes and functions removed."""
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                    and isinstance(body[0].value.value, str):
                node.body = body[1:] or [ast.Pass()]
    return tree


def code_digest(paths) -> str:
    """Hash of what the Python sources ``paths`` do, not of how they are written.

    Each file is parsed and its syntax tree, without docstrings, line numbers and
    comments (which the parser drops), is hashed; so a comment, a docstring, blank
    lines or a line break inside an expression change nothing, while any change to
    the code (a constant, a name, a statement) changes the digest. The tree's text
    (``ast.dump``) may differ between Python versions: a new interpreter may rerun
    the stages once.

    Parameters
    ----------
    paths : iterable of str or Path
        Source files, hashed in the order given.

    Returns
    -------
    str
        The first 16 hex digits of the SHA-256 of the trees.

    Raises
    ------
    SyntaxError
        If a file is not valid Python (naming the file).
    """
    digest = hashlib.sha256()
    for path in paths:
        path = Path(path)
        tree = ast.parse(path.read_bytes(), filename=str(path))
        digest.update(path.name.encode() + b"\0")
        digest.update(ast.dump(_without_docstrings(tree)).encode())
    return digest.hexdigest()[:16]
