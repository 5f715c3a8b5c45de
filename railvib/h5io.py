"""HDF5 stage files: atomic writes, provenance and format checks.

Every stage file written by railvib carries, as root attributes,

``format``          always ``"railvib"``
``format_version``  integer layout version (:data:`FORMAT_VERSION`)
``kind``            the class stored (``"ModalSet"``, ``"DampedModalSet"``, ...)
``railvib_version`` the package version that wrote it
``provenance``      JSON: the config section the stage was computed from, its hash, ...
``health``          JSON: numerical health figures (modes kept, orthogonality error, ...)
``units``           JSON: dataset name -> SI unit
``checksums``       JSON: object name -> SHA-256 (hex) of its bytes, dtype and shape
                    (datasets) or of its attributes (groups, ``"/"`` for the root)

Files are written under a temporary name in the target directory and renamed into
place only when complete (:func:`atomic_h5`), so an interrupted run never leaves a
half-written file under the final name. Every dataset and every attribute is hashed
when the file is completed (:func:`atomic_h5`) and checked when it is opened
(:func:`open_stage`), so a truncated, bit-flipped or edited file is refused, naming the
object that changed.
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
    """SHA-256 (hex, first 16 characters) of a config section's canonical JSON
    (:func:`railvib.verify.section_hash`, which the workflow computes at parse time)."""
    from railvib.verify import section_hash

    return section_hash(section)


# ------------------------------------------------------------------ checksums
_BLOCK_BYTES = 1 << 26       # datasets are hashed in blocks of rows of about 64 MB
_SKIP_ATTRS = ("checksums", "complete")


def _attr_text(value: Any) -> str:
    if isinstance(value, bytes):
        value = value.decode("utf-8", "replace")
    if hasattr(value, "tolist"):
        value = value.tolist()
    return json.dumps(value, sort_keys=True, default=str)


def _attrs_digest(obj) -> str:
    h = hashlib.sha256()
    for name in sorted(obj.attrs):
        if obj.name == "/" and name in _SKIP_ATTRS:
            continue
        h.update(f"{name}={_attr_text(obj.attrs[name])}\n".encode())
    return h.hexdigest()


def _dataset_digest(ds: h5py.Dataset) -> str:
    h = hashlib.sha256(f"{ds.dtype.str}{ds.shape}".encode())
    h.update(_attrs_digest(ds).encode())
    if ds.shape is None or ds.ndim == 0 or ds.dtype.kind in "OSU":
        h.update(_attr_text(ds[()]).encode())
        return h.hexdigest()
    row_bytes = max(1, int(np.prod(ds.shape[1:], dtype=np.int64)) * ds.dtype.itemsize)
    step = max(1, _BLOCK_BYTES // row_bytes)
    for start in range(0, ds.shape[0], step):
        h.update(np.ascontiguousarray(ds[start:start + step]).tobytes())
    return h.hexdigest()


def checksums(h5: h5py.File) -> dict:
    """SHA-256 of every dataset (bytes, dtype, shape, attributes) and of the attributes of
    every group, keyed by the object's name (``"/"`` the root, without ``checksums`` and
    ``complete``)."""
    out = {"/": _attrs_digest(h5)}

    def visit(name, obj):
        out[name] = _dataset_digest(obj) if isinstance(obj, h5py.Dataset) else _attrs_digest(obj)

    h5.visititems(visit)
    return out


_VERIFIED: set = set()        # (path, inode, size, mtime) of files verified in this process


def verify_checksums(h5: h5py.File, path: Path) -> None:
    """Raise StageFileError unless every object of ``h5`` has the checksum recorded at
    write time. A file is verified once per process (keyed by inode, size and mtime)."""
    st = path.stat()
    key = (str(path.resolve()), st.st_ino, st.st_size, st.st_mtime_ns)
    if key in _VERIFIED:
        return
    if "checksums" not in h5.attrs:
        raise StageFileError(f"{path} records no checksums (written by an older railvib, or not by "
                             "railvib.h5io.atomic_h5); its data cannot be verified: rebuild it")
    recorded = read_json_attr(h5, "checksums")
    try:
        actual = checksums(h5)
    except (OSError, RuntimeError, ValueError) as exc:
        raise StageFileError(f"{path}: its data cannot be read back (damaged file): {exc}") from exc
    changed = sorted(n for n in set(recorded) | set(actual) if recorded.get(n) != actual.get(n))
    if changed:
        shown = ", ".join(changed[:8]) + (f" and {len(changed) - 8} more" if len(changed) > 8 else "")
        raise StageFileError(f"{path} has been modified or damaged since it was written: the checksum of "
                             f"{shown} differs from the one recorded at write time")
    _VERIFIED.add(key)


def remove_stale_temporaries(path: str | os.PathLike) -> list[Path]:
    """Remove the temporary files that an interrupted :func:`atomic_h5` of ``path`` left
    (``.<name>.<pid>.tmp.h5`` whose process no longer runs). Returns the removed paths."""
    path = Path(path)
    removed = []
    for tmp in path.parent.glob(f".{path.name}.*.tmp.h5"):
        pid = tmp.name[len(path.name) + 2:-len(".tmp.h5")]
        if pid.isdigit() and int(pid) != os.getpid() and _pid_alive(int(pid)):
            continue
        try:
            tmp.unlink()
            removed.append(tmp)
        except FileNotFoundError:
            pass
    return removed


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@contextlib.contextmanager
def atomic_h5(path: str | os.PathLike) -> Iterator[h5py.File]:
    """Open ``path`` for writing so that it appears only once complete.

    The file is written as ``.<name>.<pid>.tmp.h5`` in the same directory and
    renamed to ``path`` when the ``with`` block exits without an exception; on
    an exception the temporary file is removed and ``path`` is left untouched.
    Before the rename every object's checksum is recorded (:func:`checksums`).
    Temporaries of ``path`` left by killed writers are removed first.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp.h5")
    try:
        with h5py.File(tmp, "w") as h5:
            yield h5
            h5.flush()
            h5.attrs["checksums"] = to_json(checksums(h5))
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


def open_stage(path: str | os.PathLike, kind: str | tuple[str, ...] | None) -> h5py.File:
    """Open a stage file read-only after checking that it is a complete railvib file
    (of kind ``kind``; ``None``: any kind).

    Raises
    ------
    StageFileError
        If the file does not exist, is not HDF5, was not written by railvib, was
        not completed, has another layout version, holds another kind, or if any
        dataset or attribute differs from what was written (:func:`verify_checksums`).
    """
    path = Path(path)
    kinds = (kind,) if isinstance(kind, str) else None if kind is None else tuple(kind)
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
        if kinds is not None and got not in kinds:
            raise StageFileError(f"{path} holds kind {got!r}; expected one of {kinds}")
        verify_checksums(h5, path)
    except BaseException:
        h5.close()
        raise
    return h5


def read_json_attr(h5: h5py.File, name: str) -> dict:
    """The JSON attribute ``name`` of ``h5`` as a dict (``{}`` if absent)."""
    raw = h5.attrs.get(name, "{}")
    return json.loads(raw if isinstance(raw, str) else raw.decode())


def require(h5: h5py.File, names: tuple[str, ...]) -> None:
    """Raise StageFileError naming the first missing dataset."""
    for name in names:
        if name not in h5:
            raise StageFileError(f"{h5.filename} lacks dataset {name!r} (truncated or foreign file)")


def load_arrays(path: str | os.PathLike, kind: str, names: tuple[str, ...]) -> dict:
    """The datasets ``names`` of a stage file of kind ``kind``, checked like every stage file
    (:func:`open_stage`: format, completion, kind, checksums; :func:`require`)."""
    with open_stage(path, kind) as h5:
        require(h5, names)
        return {name: h5[name][()] for name in names}
