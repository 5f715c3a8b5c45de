"""HDF5 stage files: atomic writes, provenance and format checks.

Every stage file written by railvib carries, as root attributes,

``format``          always ``"railvib"``
``format_version``  integer layout version (:data:`FORMAT_VERSION`)
``kind``            the class stored (``"ModalSet"``, ``"DampedModalSet"``, ...)
``railvib_version`` the package version that wrote it
``provenance``      JSON: the config section the stage was computed from, its hash, ...
``health``          JSON: numerical health figures (modes kept, orthogonality error, ...)
``units``           JSON: dataset name -> SI unit

Files are written under a temporary name in the target directory and renamed into
place only when complete (:func:`atomic_h5`), so an interrupted run never leaves a
half-written file under the final name.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
from pathlib import Path
from typing import Any, Iterator

import h5py
import numpy as np

FORMAT = "railvib"
FORMAT_VERSION = 1


class StageFileError(ValueError):
    """A stage file is missing, truncated, foreign or of the wrong kind."""


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.floating,)):
        return float(obj)
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def to_json(obj: Any) -> str:
    """Deterministic JSON (sorted keys) used for attributes and hashes."""
    return json.dumps(obj, sort_keys=True, default=_json_default)


def config_hash(section: Any) -> str:
    """SHA-256 (hex, first 16 characters) of a config section's canonical JSON."""
    return hashlib.sha256(to_json(section).encode()).hexdigest()[:16]


@contextlib.contextmanager
def atomic_h5(path: str | os.PathLike) -> Iterator[h5py.File]:
    """Open ``path`` for writing so that it appears only once complete.

    The file is written as ``.<name>.<pid>.tmp.h5`` in the same directory and
    renamed to ``path`` when the ``with`` block exits without an exception; on
    an exception the temporary file is removed and ``path`` is left untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp.h5")
    try:
        with h5py.File(tmp, "w") as h5:
            yield h5
            h5.attrs["complete"] = True
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_header(h5: h5py.File, kind: str, *, provenance: dict | None = None,
                 health: dict | None = None, units: dict | None = None) -> None:
    """Write the standard root attributes of a stage file."""
    from railvib import __version__

    h5.attrs["format"] = FORMAT
    h5.attrs["format_version"] = FORMAT_VERSION
    h5.attrs["kind"] = kind
    h5.attrs["railvib_version"] = __version__
    h5.attrs["provenance"] = to_json(provenance or {})
    h5.attrs["health"] = to_json(health or {})
    h5.attrs["units"] = to_json(units or {})


def open_stage(path: str | os.PathLike, kind: str | tuple[str, ...]) -> h5py.File:
    """Open a stage file read-only after checking that it is a complete railvib file.

    Raises
    ------
    StageFileError
        If the file does not exist, is not HDF5, was not written by railvib, was
        not completed, has another layout version, or holds another kind.
    """
    path = Path(path)
    kinds = (kind,) if isinstance(kind, str) else tuple(kind)
    if not path.exists():
        raise StageFileError(f"stage file {path} does not exist")
    try:
        h5 = h5py.File(path, "r")
    except OSError as exc:
        raise StageFileError(f"{path} is not a readable HDF5 file (truncated or foreign): {exc}") from exc
    try:
        fmt = h5.attrs.get("format")
        if fmt != FORMAT:
            raise StageFileError(f"{path} is not a railvib stage file (attribute format={fmt!r})")
        if not h5.attrs.get("complete", False):
            raise StageFileError(f"{path} was not completed (no 'complete' attribute)")
        ver = int(h5.attrs.get("format_version", -1))
        if ver != FORMAT_VERSION:
            raise StageFileError(f"{path} has format_version {ver}; this railvib reads {FORMAT_VERSION}")
        got = h5.attrs.get("kind")
        if got not in kinds:
            raise StageFileError(f"{path} holds kind {got!r}; expected one of {kinds}")
    except BaseException:
        h5.close()
        raise
    return h5


def read_json_attr(h5: h5py.File, name: str) -> dict:
    raw = h5.attrs.get(name, "{}")
    return json.loads(raw if isinstance(raw, str) else raw.decode())


def require(h5: h5py.File, names: tuple[str, ...]) -> None:
    """Raise StageFileError naming the first missing dataset."""
    for name in names:
        if name not in h5:
            raise StageFileError(f"{h5.filename} lacks dataset {name!r} (truncated or foreign file)")
