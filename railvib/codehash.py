"""Code hashes of the workflow's stages, derived from what each stage's script imports.

Snakemake reruns a rule when its ``script:`` file changes, but not when a library
module that the script imports changes (docs/snakemake.md). Every rule therefore
carries a ``code`` param: the hash of the *import closure* of its script, i.e. every
``railvib`` module the script can execute (the modules it imports, what they import
in turn, function-level imports included, and the packages' ``__init__``), plus the
package data files those modules name (``railvib/data/trains.yaml``). Editing any of
them changes the param and reruns the stage and everything downstream; editing a
module outside the closure reruns nothing.

The closure is found by walking the modules' syntax trees (:mod:`ast`), without
importing them, so that the workflow's parse stays instant (no numpy, scipy or h5py).
It is conservative: an import inside ``if TYPE_CHECKING:`` or an untaken branch
counts, as it might run. Each module enters by :func:`railvib.naming.code_digest` of
its file (its syntax tree without docstrings), so editing a comment or a docstring
reruns nothing.

This module is imported while Snakemake parses the workflow: standard library only.
"""

from __future__ import annotations

import ast
import hashlib
from pathlib import Path

from railvib.naming import code_digest

PACKAGE = "railvib"


class _Sources:
    """Parsed facts of each file under ``root``, each file read once."""

    def __init__(self, root: Path):
        self.root = Path(root)
        self._facts = {}

    def facts(self, path: Path, module: str | None) -> tuple[set[str], list[Path], str]:
        """(railvib modules imported, package data files named, code digest) of ``path``."""
        key = (Path(path), module)
        if key not in self._facts:
            tree = ast.parse(Path(path).read_bytes(), filename=str(path))
            imports, strings = [], []
            for node in ast.walk(tree):
                if isinstance(node, (ast.Import, ast.ImportFrom)):
                    imports.append(node)
                elif isinstance(node, ast.Constant) and isinstance(node.value, str):
                    strings.append(node.value)
            self._facts[key] = (_imported_modules(imports, path, module, self.root), _data_files(strings, self.root),
                                code_digest([path]) if module is not None else "")
        return self._facts[key]

    def closure(self, script: Path) -> list[str]:
        todo = sorted(self.facts(script, None)[0])
        seen = set()
        while todo:
            mod = todo.pop()
            if mod not in seen:
                seen.add(mod)
                todo.extend(sorted(self.facts(module_file(mod, self.root), mod)[0] - seen))
        return sorted(seen)

    def code_hash(self, script: Path) -> str:
        digest = hashlib.sha256()
        for mod in self.closure(script):
            _, data, code = self.facts(module_file(mod, self.root), mod)
            digest.update(f"{mod}\0{code}\0".encode())
            for path in data:
                digest.update(f"{path.relative_to(self.root).as_posix()}\0".encode())
                digest.update(hashlib.sha256(path.read_bytes()).hexdigest().encode() + b"\0")
        return digest.hexdigest()[:16]


def module_file(module: str, root: Path) -> Path | None:
    """Source file of the dotted ``module`` (``railvib.track.modes``) under ``root``
    (the directory holding the ``railvib`` package); None if it is not a module there."""
    parts = module.split(".")
    if parts[0] != PACKAGE:
        return None
    base = Path(root).joinpath(*parts)
    if base.with_suffix(".py").is_file():
        return base.with_suffix(".py")
    if (base / "__init__.py").is_file():
        return base / "__init__.py"
    return None


def _is_package(module: str, root: Path) -> bool:
    f = module_file(module, root)
    return f is not None and f.name == "__init__.py"


def _imported_modules(imports, path: Path, module: str | None, root: Path) -> set[str]:
    """The ``railvib`` modules that the import statements ``imports`` (every one in the
    file ``path``, at any depth) bring in.

    ``module`` is the file's own dotted name (None for a script outside the package),
    needed to resolve relative imports. ``from pkg import name`` counts ``pkg`` and,
    when ``pkg.name`` is a module, that module too; every module brings its parent
    packages (importing ``railvib.track.modes`` runs ``railvib/__init__.py`` and
    ``railvib/track/__init__.py``).
    """
    if module is None:
        package = None
    else:
        package = module if _is_package(module, root) else module.rpartition(".")[0]
    found = set()
    for node in imports:
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".") if package else []
                if node.level > len(parts):
                    raise ImportError(f"{path}: relative import outside the {PACKAGE} package")
                head = ".".join(parts[:len(parts) - (node.level - 1)])
                base = f"{head}.{node.module}" if node.module else head
            else:
                base = node.module
            found.add(base)
            found.update(f"{base}.{alias.name}" for alias in node.names)
    out = set()
    for name in found:
        parts = name.split(".")
        for i in range(1, len(parts) + 1):
            prefix = ".".join(parts[:i])
            if module_file(prefix, root) is not None:
                out.add(prefix)
    return out


def _data_files(strings, root: Path) -> list[Path]:
    """Package data files that a module names by a string literal (one of ``strings``)
    relative to the package directory (``"data/trains.yaml"``); existing non-Python
    files only."""
    pkg = Path(root) / PACKAGE
    out = set()
    for text in strings:
        if "/" in text and "\n" not in text and len(text) < 200 and not text.startswith("/"):
            candidate = pkg / text
            if candidate.suffix != ".py" and candidate.is_file():
                out.add(candidate)
    return sorted(out)


def import_closures(scripts, root: Path) -> dict[str, list[str]]:
    """Every ``railvib`` module that each script can execute, as ``{stem: sorted module
    names}`` (the package ``railvib`` itself included); arguments and errors as for
    :func:`script_code_hashes`, whose hashes are taken over these modules."""
    sources = _Sources(root)
    return {Path(s).stem: sources.closure(Path(s)) for s in sorted(scripts)}


def script_code_hashes(scripts, root: Path) -> dict[str, str]:
    """The code hash of each workflow script, keyed by the script's stem.

    Parameters
    ----------
    scripts : iterable of Path
        Workflow scripts (``workflow/scripts/*.py``).
    root : Path
        The directory holding the ``railvib`` package (the repository).

    Returns
    -------
    dict
        ``{stem: hash}``, the hash being the first 16 hex digits of a SHA-256 over the
        names and code digests of the script's import closure and the bytes of the
        package data files its modules name. The script itself is not in it (Snakemake's
        own code trigger covers the script).

    Raises
    ------
    FileNotFoundError
        If a script does not exist.
    SyntaxError
        If a script or a module in its closure is not valid Python (naming the file).
    """
    sources = _Sources(root)
    return {Path(s).stem: sources.code_hash(Path(s)) for s in sorted(scripts)}
