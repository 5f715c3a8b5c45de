"""Stage code hashes derived from the scripts' import closures (railvib.codehash).

* every railvib module a script loads when it runs lies in its closure;
* editing a leaf module (_checks.py) in a copy changes the hash of every stage whose
  script reaches it, and of no other; a docstring or comment edit changes nothing;
* relative imports, `from pkg import submodule`, packages' __init__ and the package
  data a module names are followed (a synthetic package);
* every rule with a script passes the code hash of that very script;
* the closure walk never imports numpy or scipy (the workflow's parse stays instant).
"""
import json
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from railvib import codehash

REPO = Path(__file__).resolve().parents[1]
SCRIPTS = sorted((REPO / "workflow" / "scripts").glob("*.py"))

# Runs each script's top-level imports in a forked child of one interpreter (numpy,
# scipy, h5py and matplotlib preloaded once) and prints the railvib modules loaded.
_RUNTIME_PROBE = textwrap.dedent("""
    import ast, json, os, sys
    import numpy, scipy.sparse, scipy.linalg, h5py, matplotlib
    matplotlib.use("Agg")
    out = {}
    for path in sys.argv[1:]:
        r, w = os.pipe()
        pid = os.fork()
        if pid == 0:
            os.close(r)
            tree = ast.parse(open(path).read())
            body = [n for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))]
            exec(compile(ast.Module(body=body, type_ignores=[]), path, "exec"), {})
            mods = sorted(m for m in sys.modules if m == "railvib" or m.startswith("railvib."))
            os.write(w, json.dumps(mods).encode())
            os._exit(0)
        os.close(w)
        data = b""
        while chunk := os.read(r, 65536):
            data += chunk
        _, status = os.waitpid(pid, 0)
        out[os.path.basename(path)[:-3]] = json.loads(data) if status == 0 else None
    print(json.dumps(out))
""")


@pytest.fixture(scope="module")
def runtime_modules():
    res = subprocess.run([sys.executable, "-c", _RUNTIME_PROBE, *map(str, SCRIPTS)], cwd=REPO,
                         capture_output=True, text=True, timeout=600,
                         env={"PYTHONPATH": str(REPO), "MPLBACKEND": "Agg", "PATH": "/usr/bin:/bin"})
    assert res.returncode == 0, res.stderr[-3000:]
    out = json.loads(res.stdout.splitlines()[-1])
    assert all(v is not None for v in out.values()), out
    return out


def test_closure_holds_every_module_a_script_loads(runtime_modules):
    assert set(runtime_modules) == {s.stem for s in SCRIPTS}
    closures = codehash.import_closures(SCRIPTS, REPO)
    for script in SCRIPTS:
        closure = set(closures[script.stem])
        loaded = set(runtime_modules[script.stem])
        assert loaded, script.stem
        assert loaded <= closure, (script.stem, sorted(loaded - closure))


def _copy(tmp_path):
    for name in ("railvib", "workflow"):
        shutil.copytree(REPO / name, tmp_path / name, ignore=shutil.ignore_patterns("__pycache__"))
    return tmp_path


def _hashes(root):
    return codehash.script_code_hashes((root / "workflow" / "scripts").glob("*.py"), root)


def test_leaf_edit_reruns_exactly_the_stages_reaching_it(tmp_path, runtime_modules):
    root = _copy(tmp_path)
    before = _hashes(root)
    closures = codehash.import_closures((root / "workflow" / "scripts").glob("*.py"), root)
    reach = {stem for stem, mods in closures.items() if "railvib._checks" in mods}
    leaf = root / "railvib" / "_checks.py"
    text = leaf.read_text()
    assert text.startswith('"""')
    leaf.write_text('"""Edited docstring. ' + text[3:] + "\n# a comment\n")
    assert _hashes(root) == before
    leaf.write_text(text + "\n_TOUCHED = 1\n")
    after = _hashes(root)
    changed = {k for k in before if after[k] != before[k]}
    assert changed == reach
    # every stage that loads _checks when it runs is among them; some stages do not
    # reach it at all and keep their hash (layer_eigen; plot_mesh_study reaches it
    # through results -> indicators since the figures landed)
    assert {k for k, mods in runtime_modules.items() if "railvib._checks" in mods} <= changed
    assert {"couple_ground", "fix_ground", "response", "study_indicators", "plot_mesh_study"} <= changed
    assert "layer_eigen" not in changed and changed != set(before)


def test_unrelated_module_edit_changes_no_stage(tmp_path):
    root = _copy(tmp_path)
    before = _hashes(root)
    (root / "railvib" / "not_imported.py").write_text("X = 1\n")
    assert _hashes(root) == before


def test_synthetic_package_closure(tmp_path):
    pkg = tmp_path / "railvib"
    (pkg / "sub" / "data").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from . import b\n\ndef f():\n    from .sub import d\n    return d\n")
    (pkg / "b.py").write_text("import numpy\nimport railvib.sub.c as c\n")
    (pkg / "sub" / "__init__.py").write_text("from ..e import E\n")
    (pkg / "sub" / "c.py").write_text("")
    (pkg / "sub" / "d.py").write_text('TABLE = "sub/data/t.yaml"\n')
    (pkg / "sub" / "data" / "t.yaml").write_text("a: 1\n")
    (pkg / "e.py").write_text("E = 1\n")
    (pkg / "unused.py").write_text("from railvib import e\n")
    script = tmp_path / "s.py"
    script.write_text("import os\nfrom railvib.a import f\n")
    assert codehash.import_closures([script], tmp_path)["s"] == [
        "railvib", "railvib.a", "railvib.b", "railvib.e", "railvib.sub", "railvib.sub.c", "railvib.sub.d"]
    h0 = codehash.script_code_hashes([script], tmp_path)["s"]
    (pkg / "sub" / "data" / "t.yaml").write_text("a: 2\n")
    h1 = codehash.script_code_hashes([script], tmp_path)["s"]
    (pkg / "unused.py").write_text("from railvib import e\nY = 2\n")
    assert codehash.script_code_hashes([script], tmp_path)["s"] == h1 != h0
    (pkg / "sub" / "c.py").write_text("syntax error here\n")
    with pytest.raises(SyntaxError, match="c.py"):
        codehash.script_code_hashes([script], tmp_path)


def test_every_rule_passes_its_own_scripts_code_hash():
    named = set()
    for smk in sorted((REPO / "workflow" / "rules").glob("*.smk")):
        text = smk.read_text()
        # a rule's block: from its `rule` line to the next one
        for block in re.split(r"\n(?=\s*rule\b[^\n]*:)", text):
            script = re.search(r'script:\s*\n\s*"\.\./scripts/(\w+)\.py"', block)
            codes = re.findall(r'code=STAGE_CODE\["(\w+)"\]', block)
            if script:
                named.add(script.group(1))
                assert codes == [script.group(1)], (smk.name, block[:200])
            else:
                assert not codes, (smk.name, block[:200])
    assert named == {s.stem for s in SCRIPTS}


def test_closure_walk_imports_no_numpy():
    code = ("import sys; from pathlib import Path; from railvib import codehash; "
            f"codehash.script_code_hashes(Path({str(REPO)!r}).joinpath('workflow', 'scripts').glob('*.py'), "
            f"Path({str(REPO)!r})); "
            "print(sorted(m for m in ('numpy', 'scipy', 'h5py', 'matplotlib') if m in sys.modules))")
    res = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=120,
                         env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"})
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "[]"
