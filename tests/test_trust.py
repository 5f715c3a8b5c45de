"""Issue 23: nothing is trusted unchecked.

Unit checks of the stage-file guards (railvib.h5io checksums, railvib.verify
expectations, stale temporaries), then probes of the workflow on the tiny ground
(tests/data/tiny.yaml): a finished run's files all match what the workflow expects; a
swapped, tampered or damaged file stops the job that reads it, naming the file, what it
records, what was expected and the rebuild command; a SIGKILLed stage rerun gives
identical indicators and leaves no temporary file.
"""
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

from railvib import h5io, verify
from config_edit import set_key
from railvib.modalset import ModalSet
from workflow_copy import copy_workflow, run_snakemake

REPO = Path(__file__).resolve().parents[1]


def _ms(n=6, m=3):
    rng = np.random.default_rng(0)
    return ModalSet(freq_hz=np.arange(1.0, m + 1), shapes=rng.standard_normal((n, m)),
                    coords=np.zeros((n, 3)), component=np.arange(n) % 3, groups={"g": np.array([1, 2])})


# ------------------------------------------------------------------ checksums (h5io)
def test_every_dataset_and_attribute_is_checksummed(tmp_path):
    path = tmp_path / "m.h5"
    _ms().save(path)
    with h5py.File(path, "r") as h5:
        sums = h5io.read_json_attr(h5, "checksums")
    assert {"/", "freq_hz", "shapes", "coords", "component", "groups", "groups/g"} <= set(sums)
    assert ModalSet.load(path).n_modes == 3


@pytest.mark.parametrize("edit, name", [
    (lambda h5: h5["freq_hz"].__setitem__(slice(1, None), h5["freq_hz"][1:] * 2), "freq_hz"),
    (lambda h5: h5["shapes"].__setitem__((0, 0), h5["shapes"][0, 0] * (1 + 1e-15)), "shapes"),
    (lambda h5: h5["groups/g"].__setitem__(0, 0), "groups/g"),
    (lambda h5: h5.attrs.__setitem__("provenance", h5io.to_json({"workflow": {"config_hash": "x"}})), "/"),
    (lambda h5: h5.create_dataset("extra", data=[1.0]), "extra"),
])
def test_edited_file_refused_naming_the_object(tmp_path, edit, name):
    path = tmp_path / "m.h5"
    _ms().save(path)
    with h5py.File(path, "a") as h5:
        edit(h5)
    with pytest.raises(h5io.StageFileError,
                       match=rf"m\.h5 has been modified or damaged .*checksum of {re.escape(name)}"):
        ModalSet.load(path)


def test_damaged_bytes_refused(tmp_path):
    path = tmp_path / "m.h5"
    ms = _ms(n=600, m=40)
    ms.save(path)
    raw = bytearray(path.read_bytes())
    with h5py.File(path, "r") as h5:
        offset = h5["shapes"].id.get_offset()
    raw[offset + 1000] ^= 0xFF                       # one flipped byte inside the shapes
    path.write_bytes(bytes(raw))
    with pytest.raises(h5io.StageFileError, match="checksum of shapes differs"):
        ModalSet.load(path)


def test_file_without_checksums_refused(tmp_path):
    path = tmp_path / "old.h5"
    with h5py.File(path, "w") as h5:
        h5io.write_header(h5, "ModalSet")
        h5.attrs["complete"] = True
    with pytest.raises(h5io.StageFileError, match="records no checksums.*rebuild it"):
        h5io.open_stage(path, "ModalSet")


def test_stale_temporaries_removed(tmp_path):
    path = tmp_path / "m.h5"
    dead = tmp_path / ".m.h5.999999999.tmp.h5"                 # a writer that was SIGKILLed
    mine_alive = tmp_path / f".m.h5.{os.getppid()}.tmp.h5"      # a live process: left alone
    other = tmp_path / ".n.h5.999999999.tmp.h5"                 # another stage's: left alone
    for p in (dead, mine_alive, other):
        p.write_bytes(b"x" * 100)
    assert h5io.remove_stale_temporaries(path) == [dead]
    assert not dead.exists() and mine_alive.exists() and other.exists()
    dead.write_bytes(b"x")
    _ms().save(path)                                            # atomic_h5 cleans up too
    assert not dead.exists()
    verify.start_stage([], [str(tmp_path / "n.h5")], {})
    assert not other.exists()


def test_load_arrays_names_the_file(tmp_path):
    path = tmp_path / "flex.h5"
    with h5io.atomic_h5(path) as h5:
        h5io.write_header(h5, "RailFlexibility")
        h5.create_dataset("residual_m_n", data=np.eye(2))
    assert np.array_equal(h5io.load_arrays(path, "RailFlexibility", ("residual_m_n",))["residual_m_n"], np.eye(2))
    with pytest.raises(h5io.StageFileError, match="flex.h5 lacks dataset 'flexibility_m_n'"):
        h5io.load_arrays(path, "RailFlexibility", ("flexibility_m_n",))
    path.write_bytes(path.read_bytes()[:200])
    with pytest.raises(h5io.StageFileError, match="flex.h5 is not a readable HDF5 file"):
        h5io.load_arrays(path, "RailFlexibility", ("residual_m_n",))


def test_verify_command_finds_damaged_files(tmp_path, capsys):
    good, bad = tmp_path / "a" / "good.h5", tmp_path / "a" / "b" / "bad.h5"
    for p in (good, bad):
        _ms().save(p)
    with h5py.File(bad, "a") as h5:
        h5["freq_hz"][0] = 7.0
    (tmp_path / "a" / ".good.h5.999999999.tmp.h5").write_bytes(b"x")
    assert verify.main([str(tmp_path)]) == 1
    out = capsys.readouterr().out
    assert re.search(r"DAMAGED .*bad\.h5 has been modified .*freq_hz", out) and "TEMPORARY" in out
    assert "1 of 2 stage files verified; 1 damaged" in out
    bad.unlink()
    assert verify.main([str(tmp_path)]) == 0

# ------------------------------------------------------------------ expectations (verify)
def test_section_hash_is_the_recorded_config_hash():
    section = dict(a=1.5, b=[1, 2], c={"z": None, "y": "s"}, n=np.float64(0.25), arr=np.arange(3), p=Path("x/y"))
    assert verify.section_hash(section) == h5io.config_hash(section)
    assert verify.section_hash({"a": 1, "b": 2}) == verify.section_hash({"b": 2, "a": 1})
    assert verify.section_hash({"a": 1}) != verify.section_hash({"a": 1.0})


def _stage_file(path, stage="fix_ground", section=None, code="c1", kind="ModalSet"):
    from railvib.stage import with_provenance

    ms = _ms()
    ms = with_provenance(ms, stage, {"f": 30.0} if section is None else section, code)
    ms.save(path)
    return path


@pytest.mark.parametrize("change, match", [
    (dict(stage="couple_ground"), r"written by stage 'couple_ground', expected 'fix_ground'"),
    (dict(section={"f": 40.0}), r"records config hash \w+ \(section \{\"f\": 40.0\}\), expected \w+ from the current"),
    (dict(code="old"), r"records code hash old, expected c1"),
])
def test_foreign_stage_file_refused_with_rebuild_hint(tmp_path, change, match):
    path = _stage_file(tmp_path / "fixed.h5", **change)
    exp = verify.expectation("fix_ground", "ModalSet", {"f": 30.0}, "c1")
    with pytest.raises(verify.StageMismatch, match=r"fixed\.h5 is not the file the workflow expects \(read by rule "
                       r"damp_ground\): .*" + match + r".*snakemake --forcerun fix_ground <target>"):
        verify.check_stage_file(path, exp, "damp_ground")
    assert verify.check_stage_file(_stage_file(tmp_path / "ok.h5"), exp)["stage"] == "fix_ground"


def test_wrong_kind_and_unchecked_input_refused(tmp_path):
    path = _stage_file(tmp_path / "fixed.h5")
    exp = verify.expectation("damp_ground", "DampedModalSet", {"f": 30.0}, "c1")
    with pytest.raises(verify.StageMismatch, match=r"holds kind 'ModalSet', expected 'DampedModalSet'"):
        verify.check_stage_file(path, exp)
    with pytest.raises(verify.StageMismatch, match=r"other\.h5: the rule r has no expectation"):
        verify.check_inputs({str(path): None}, [str(path), str(tmp_path / "other.h5")], "r")
    verify.check_inputs({str(path): None}, [str(path)])          # a file no stage writes: not checked


def test_damaged_input_gets_the_rebuild_hint(tmp_path):
    path = _stage_file(tmp_path / "fixed.h5")
    path.write_bytes(path.read_bytes()[:300])
    exp = verify.expectation("fix_ground", "ModalSet", {"f": 30.0}, "c1")
    with pytest.raises(h5io.StageFileError, match=r"not a readable HDF5 .*\(read by rule damp_ground\); rebuild it: "
                       r"`snakemake --forcerun fix_ground"):
        verify.check_stage_file(path, exp, "damp_ground")


# ------------------------------------------------------------------ indicator tables (results.read_rows)
def _csv(tmp_path, n=6):
    from railvib import results

    rows = [dict(case="", distance_m=5.0 + i // 3, direction="xyz"[i % 3], ppv_m_s=1e-3, kbfmax_m_s=5e-4,
                 vdb_db=90.0) for i in range(n)]
    path = tmp_path / "r_indicators.csv"
    results.write_rows(rows, path)
    return path


@pytest.mark.parametrize("text, match", [
    ("garbage,,,\n", r"header \['garbage', '', '', ''\] is not an indicator table's"),
    ("", r"header None is not"),
    (None, r"4 rows, expected 6 \(receivers x directions\)"),
    ("nan", r"line 3: ppv_m_s = 'nan', expected a finite number >= 0"),
    ("neg", r"line 3: kbfmax_m_s = '-1', expected a finite number >= 0"),
    ("dir", r"line 3: direction 'w', expected one of"),
    ("short", r"line 3: 5 fields, expected 6"),
])
def test_bad_indicator_table_refused(tmp_path, text, match):
    from railvib import results

    path = _csv(tmp_path)
    lines = path.read_text().splitlines()
    if text is None:
        path.write_text("\n".join(lines[:5]) + "\n")
    elif text == "nan":
        lines[2] = lines[2].replace("0.001", "nan", 1)
    elif text == "neg":
        lines[2] = ",".join(lines[2].split(",")[:4] + ["-1"] + lines[2].split(",")[5:])
    elif text == "dir":
        lines[2] = lines[2].replace(",y,", ",w,")
    elif text == "short":
        lines[2] = lines[2].rsplit(",", 1)[0]
    else:
        path.write_text(text)
    if text in ("nan", "neg", "dir", "short"):
        path.write_text("\n".join(lines) + "\n")
    with pytest.raises(results.TableError, match=r"r_indicators\.csv.*" + match + r".*--forcerun indicators"):
        results.read_rows(path, n_rows=6)
    assert len(results.read_rows(_csv(tmp_path), n_rows=6)) == 6


# ------------------------------------------------------------------ config: cases, non-finite numbers, files
@pytest.fixture(scope="module")
def cfg0():
    from railvib import config as rvconfig

    return rvconfig.load_config(REPO / "config" / "config.yaml")


def _numeric_leaves(node, path=()):
    if isinstance(node, bool):
        return
    if isinstance(node, (int, float)):
        yield path
    elif isinstance(node, dict):
        for k, v in node.items():
            yield from _numeric_leaves(v, path + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _numeric_leaves(v, path + (i,))


def _set_path(cfg, path, value):
    import copy

    out = copy.deepcopy(cfg)
    set_key(out, path, value)
    return out


def _key_text(path):
    from railvib.configcheck import fmt_path

    return fmt_path(path)


def test_fuzz_non_finite_numbers_refused_naming_the_key(cfg0):
    """Every number of the default config set to inf or nan is refused, naming its key
    (inf gave ZeroDivisionError in common.smk, nan was blamed on the mesh spacing)."""
    from railvib.config import ConfigError, validate_config

    leaves = list(_numeric_leaves(cfg0))
    assert len(leaves) > 200
    for path in leaves:
        for value in (float("inf"), float("nan")):
            with pytest.raises(ConfigError, match=re.escape(f"{_key_text(path)} = {value!r}: not a finite number")):
                validate_config(_set_path(cfg0, path, value))


def test_fuzz_numbers_as_strings_refused_naming_the_key(cfg0):
    from railvib.config import ConfigError, validate_config

    rng = np.random.default_rng(23)
    leaves = list(_numeric_leaves(cfg0))
    for k in rng.choice(len(leaves), 25, replace=False):
        path = leaves[k]
        with pytest.raises(ConfigError, match=re.escape(_key_text(path))):
            validate_config(_set_path(cfg0, path, "1e9"))


@pytest.mark.parametrize("override, match", [
    ({"soil_scale": {"rayleigh_beta_s": 1.0e+6}},
     r"studies\.damping_ratio\.cases\.\w+ \(soils\.reference after its soil_scale/soil_set\): "
     r"layers\[0\]\.rayleigh_beta_s = 400\.0: 400\.0 is greater than the maximum of 0\.1"),
    ({"soil_scale": {"thickness_m": 1.0e+3}}, r"\): layers\[0\]\.thickness_m = 3000\.0: 3000\.0 is greater than the "
                                              r"maximum of 1000"),
    ({"soil_scale": {"thickness_m": 1.0e+308}}, r"\): layers\[0\]\.thickness_m = inf: not a finite number"),
])
def test_resolved_case_checked_like_the_base_config(cfg0, override, match):
    """Issue 23 item 3: soil_scale.rayleigh_beta_s 1e6 ran with beta = 400 s."""
    from railvib.config import ConfigError, validate_config

    case = next(iter(cfg0["studies"]["damping_ratio"]["cases"]))
    bad = _set_path(cfg0, ("studies", "damping_ratio", "cases", case), override)
    with pytest.raises(ConfigError, match=match):
        validate_config(bad)


def test_config_files_named_with_the_line(tmp_path):
    from railvib import config as rvconfig

    (tmp_path / "dup.yaml").write_text("time:\n  step_s: 0.001\n  step_s: 0.002\n")
    (tmp_path / "syn.yaml").write_text("time:\n  step_s: [0.001\n")
    (tmp_path / "empty.yaml").write_text("")
    with pytest.raises(rvconfig.ConfigError, match=r"dup\.yaml: duplicate key 'step_s' at line 3"):
        rvconfig.check_config_files([tmp_path / "dup.yaml"])
    with pytest.raises(rvconfig.ConfigError, match=r"syn\.yaml, line 3, column 1: invalid YAML"):
        rvconfig.check_config_files([tmp_path / "syn.yaml"])
    with pytest.raises(rvconfig.ConfigError, match=r"empty\.yaml: a config file must be a mapping.*empty file"):
        rvconfig.check_config_files([tmp_path / "empty.yaml"])
    with pytest.raises(rvconfig.ConfigError, match=r"empty\.yaml: a config file must be a mapping"):
        rvconfig.check_config_files([tmp_path / "empty.yaml"])               # refused again, not cached as read
    res = subprocess.run([sys.executable, "-m", "railvib.config", str(REPO / "config" / "config.yaml"),
                          str(tmp_path / "syn.yaml")], capture_output=True, text=True, cwd=REPO)
    assert res.returncode == 1 and "syn.yaml, line 3, column 1" in res.stderr, res.stderr
    res = subprocess.run([sys.executable, "-m", "railvib.config", str(REPO / "config" / "config.yaml"),
                          str(REPO / "tests" / "data" / "tiny.yaml")], capture_output=True, text=True, cwd=REPO)
    assert res.returncode == 0, res.stderr


def test_free_text_title_drawn_as_written(tmp_path):
    """A study description with math markup crashed the plot rule after the response ran."""
    from railvib.plotting import distance_figure, save_figure

    rows = [dict(case="a", distance_m=d, direction="z", ppv_m_s=1e-3, kbfmax_m_s=5e-4, vdb_db=90.0)
            for d in (5.0, 7.0)]
    fig = distance_figure(rows, "ppv_m_s", title=r"Reference {ground} $\undefinedmacro$ 5 $")
    save_figure(fig, tmp_path / "f.png")
    assert (tmp_path / "f.png").stat().st_size > 1000


# ------------------------------------------------------------------ impossible runs refused before work
@pytest.fixture(scope="module")
def tiny_cfg(cfg0):
    from railvib import config as rvconfig

    return rvconfig.deep_merge(cfg0, yaml.safe_load((REPO / "tests" / "data" / "tiny.yaml").read_text()))


@pytest.mark.parametrize("edits, match", [
    ({("time", "duration_s"): 0.1},
     r"time\.duration_s = 0\.1: too short for reference \(thalys at 100\.0 km/h\): the first axle .* reaches the "
     r"receivers' section \(y = 3 m\) only at 0\.468 s"),
    ({("time", "step_s"): 1.0e-9, ("time", "duration_s"): 600.0},
     r"6e\+11 time steps; the response of reference \(26 axles, 5 receivers\) would need about 1\.651e\+09 MB .*"
     r"over time\.max_response_memory_mb = 4000"),
    ({("time", "max_response_memory_mb"): 1.0}, r"would need about 49\.54 MB .* over time\.max_response_memory_mb = 1"),
    ({("receivers", "y_fraction"): 1.0}, r"receivers\.y_fraction = 1\.0: .* within 2 cells \(2 m\) of a fixed end"),
    ({("receivers", "y_fraction"): 0.0}, r"receivers\.y_fraction = 0\.0: .* fixed end"),
    ({("receivers", "distances_m"): [0.5, 5.0, 7.0, 9.0, 11.0, 15.0]},
     r"receivers\.distances_m\[0\] = 0\.5: under the track of reference .*subgrade reaches x = "),
    ({("soils", "reference", "layers", 0, "thickness_m"): 0.001},
     r"reference: soils\.reference\.layers\[0\]\.thickness_m = 0\.001 .* gives 5 cells of 0\.0002 m"),
])
def test_impossible_run_refused_before_work(tiny_cfg, edits, match):
    from railvib.config import ConfigError, validate_config

    cfg = tiny_cfg
    for path, value in edits.items():
        cfg = _set_path(cfg, path, value)
    with pytest.raises(ConfigError, match=match):
        validate_config(cfg)


def test_passage_coverage_of_the_receivers_section(tiny_cfg):
    """duration_s 1 s on the tiny ground: accepted (the first axle passes the receivers'
    section at 0.47 s; at 50 km/h at 0.94 s), and the indicators' log says they cover the
    3 of 26 axles that passed it."""
    from railvib import config as rvconfig, vehicle

    for name in rvconfig.KNOWN_TRAINS:
        assert np.allclose(rvconfig.train_axle_positions(name), vehicle.train(name).axle_positions_m, atol=1e-9)
    ref = rvconfig.case_config(tiny_cfg, "reference", "reference")["case"]
    whole = rvconfig.passage(tiny_cfg, ref)
    assert whole["n_past"] == whole["n_axles"] == 26 and whole["last_s"] < tiny_cfg["time"]["duration_s"]
    short = _set_path(tiny_cfg, ("time", "duration_s"), 1.0)
    rvconfig.validate_config(short)
    part = rvconfig.passage(short, ref)
    assert part["n_past"] == 3 and part["first_s"] == pytest.approx((10.0 + 3.0) / (100 / 3.6))


# ------------------------------------------------------------------ every rule checks what it reads
def _rule_blocks():
    for smk in sorted((REPO / "workflow" / "rules").glob("*.smk")):
        text = smk.read_text()
        for m in re.finditer(r"^( *)rule(?: (\w+))?:\n(.*?)(?=^\1rule |^\S|\Z)", text, re.M | re.S):
            name = m.group(2) or re.search(r'name:\s*f?"([^"]+)"', m.group(3)).group(1)
            yield smk.name, name, m.group(3)


def test_every_stage_rule_records_and_every_reader_checks():
    """A stage rule (an .h5 output) is registered in verify.smk with its section; every rule
    that runs a script on inputs passes params.expect and its script calls start_stage."""
    kinds = (REPO / "workflow" / "rules" / "verify.smk").read_text()
    blocks = list(_rule_blocks())
    assert len(blocks) > 15
    for smk, name, body in blocks:
        if "script:" not in body:
            continue                                        # a target: no job of its own
        outputs = body.split("output:")[1].split("log:")[0] if "output:" in body else ""
        if re.search(r'\.h5"', outputs.split(",")[0]) and name != "surface_irf":
            assert f'"{name}":' in kinds, f"{smk}: rule {name} writes a stage file but is not in verify.smk STAGE_KINDS"
            assert f"section=section_{name}" in body, f"{smk}: rule {name} has no params.section"
        assert "expect=expected_inputs" in body, f"{smk}: rule {name} has no params.expect"
        script = re.search(r'"\.\./scripts/(\w+\.py)"', body).group(1)
        text = (REPO / "workflow" / "scripts" / script).read_text()
        assert "start_stage(sm.input, sm.output, sm.params.expect, sm.rule)" in text, script


# ------------------------------------------------------------------ workflow probes (tiny ground)
needs_snakemake = pytest.mark.skipif(shutil.which("snakemake") is None, reason="snakemake not installed")
TARGET = "study_reference"


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """The tiny ground's reference study, run once (about a minute on 2 cores)."""
    wd = tmp_path_factory.mktemp("trust")
    copy_workflow(wd)
    run_snakemake(wd, "-c2", "--", TARGET)
    return wd


@pytest.fixture
def probe(run_dir, tmp_path):
    """A copy of the finished run (metadata and mtimes kept), for one probe to spoil."""
    wd = tmp_path / "wd"
    shutil.copytree(run_dir, wd, symlinks=True)
    return wd


def _one(wd: Path, pattern: str) -> Path:
    found = sorted(wd.glob(pattern))
    assert len(found) == 1, (pattern, found)
    return found[0]


def _table(wd: Path) -> bytes:
    return (wd / "results" / "studies" / "reference" / "indicators.csv").read_bytes()


def _refused(res, *patterns):
    text = res.stdout + res.stderr
    assert res.returncode != 0, text[-3000:]
    for pat in patterns:
        assert re.search(pat, text), (pat, text[-4000:])


@needs_snakemake
def test_finished_run_records_what_the_workflow_expects(run_dir):
    """Every stage file of the run is the one its readers expect (no false alarm), and a
    valid file under another stage file's name is not (what a swap would pass off)."""
    probe_smk = run_dir / "probe_expect.smk"
    probe_smk.write_text(
        'include: "Snakefile"\n'
        "import json, glob\n"
        'print("EXPECT=" + json.dumps({p: stage_expectation(p) for p in sorted(glob.glob("results/**/*.h5", '
        'recursive=True))}))\n')
    res = run_snakemake(run_dir, "-s", "probe_expect.smk", "-n", "--quiet", "rules", "--", TARGET)
    expect = yaml.safe_load(re.search(r"^EXPECT=(.*)$", res.stdout + res.stderr, re.M).group(1))
    stages = {e["stage"] for e in expect.values() if e}
    assert {"layer_eigen", "scale_layer", "fix_ground", "damp_ground", "boundary_damp_ground", "track_modes",
            "damp_track", "rail_flexibility", "couple_track", "irf", "response"} <= stages, stages
    for path, exp in expect.items():
        assert exp is not None, path
        verify.check_stage_file(run_dir / path, exp)
    layer1, layer2 = (p for p in sorted(expect) if re.search(r"/layer[12]\.h5$", p))
    with pytest.raises(verify.StageMismatch, match=r"layer2\.h5 is not the file .*records config hash"):
        verify.check_stage_file(run_dir / layer2, expect[layer1])


@needs_snakemake
def test_swapped_layer_stops_the_reader(probe):
    layer1 = _one(probe, "results/ground/*/layer1.h5")
    shutil.copy(layer1.with_name("layer2.h5"), layer1)             # as `cp` does: a new mtime
    _refused(run_snakemake(probe, "-c1", "--", TARGET, check=False),
             r"layer1\.h5 is not the file the workflow expects \(read by rule fix_ground\)",
             r"records config hash \w+ \(section .*\"name\": \"layer_2\"", r"expected \w+ from the current config",
             r"snakemake --forcerun scale_layer <target>")


@needs_snakemake
def test_tampered_layer_stops_the_reader(probe):
    with h5py.File(_one(probe, "results/ground/*/layer1.h5"), "a") as h5:
        h5["freq_hz"][10:] *= 2
    _refused(run_snakemake(probe, "-c1", "--", TARGET, check=False),
             r"layer1\.h5 has been modified or damaged since it was written: the checksum of freq_hz differs",
             r"--forcerun scale_layer")


@needs_snakemake
def test_tampered_response_refused_and_rebuilt(probe):
    """Velocities x 10 in the response file: the indicators job refuses it; rebuilt with the
    command the message gives, the table is the original one."""
    resp = _one(probe, "results/response/r*.h5")
    with h5py.File(resp, "a") as h5:
        h5["receiver_velocity_m_s"][...] *= 10
    _refused(run_snakemake(probe, "-c1", "--", TARGET, check=False),
             r"r\w+\.h5 has been modified or damaged .*receiver_velocity_m_s .*\(read by rule indicators\)",
             r"--forcerun response")
    before = _table(probe)
    run_snakemake(probe, "-c2", "--forcerun", "response", "--", TARGET)
    assert _table(probe) == before


@needs_snakemake
def test_truncated_file_with_old_mtime_refused_when_read(probe):
    """A truncated file whose mtime is restored reruns nothing (the results downstream were
    made from the intact file); any job that reads it refuses it."""
    layer = _one(probe, "results/ground/*/layer3.h5")
    st = layer.stat()
    layer.write_bytes(layer.read_bytes()[: st.st_size // 3])
    os.utime(layer, ns=(st.st_atime_ns, st.st_mtime_ns))
    assert "Nothing to be done" in run_snakemake(probe, "-n", "--", TARGET).stdout
    _refused(run_snakemake(probe, "-c1", "--forcerun", "fix_ground", "--", TARGET, check=False),
             r"layer3\.h5 is not a readable HDF5 file .*\(read by rule fix_ground\); rebuild it: "
             r"`snakemake --forcerun scale_layer")


@needs_snakemake
def test_sigkill_then_rerun_gives_identical_indicators(probe):
    """SIGKILL of the whole job (Snakemake and the response script, one process group) in
    the middle of the response; --unlock and a rerun finish with bitwise the same table and
    leave no temporary file (a killed writer's .tmp.h5 is removed when the stage starts)."""
    before = _table(probe)
    log = _one(probe, "logs/response/r*.log")
    log.unlink()
    resp = _one(probe, "results/response/r*.h5").stem
    for done in [*(probe / "results" / "response").iterdir(), *(probe / "results" / "studies").rglob("*.csv"),
                 *(probe / "results" / "figures").glob("fig7-*")]:
        done.unlink()                                  # the response and everything after it not yet run
    cmd = [sys.executable, "-m", "snakemake", "--configfile", "config/config.yaml", "tiny.yaml", "-c1", "--", TARGET]
    proc = subprocess.Popen(cmd, cwd=probe, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        t0 = time.time()
        while time.time() - t0 < 300 and proc.poll() is None:
            if log.exists() and "step " in log.read_text():       # the passage is under way
                break
            time.sleep(0.2)
        assert proc.poll() is None, "the run ended before it could be killed"
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert not (probe / "results" / "response" / f"{resp}.h5").exists()
    stale = probe / "results" / "response" / f".{resp}.h5.999999999.tmp.h5"
    stale.write_bytes(b"\0" * 4096)                      # what a writer killed in its HDF5 write leaves
    run_snakemake(probe, "-c1", "--unlock")
    res = run_snakemake(probe, "-c2", "--rerun-incomplete", "--", TARGET)
    assert "rule response:" in res.stdout + res.stderr
    assert _table(probe) == before
    assert not list((probe / "results").rglob("*.tmp.h5"))


@needs_snakemake
def test_garbage_indicator_csv_refused(probe):
    csv_path = _one(probe, "results/response/r*_indicators.csv")
    csv_path.write_text("garbage,,,\n")
    _refused(run_snakemake(probe, "-c1", "--", TARGET, check=False),
             r"_indicators\.csv: header \['garbage', '', '', ''\] is not an indicator table's",
             r"--forcerun indicators")


# ------------------------------------------------------------------ config refused by the workflow (dry runs)
@pytest.fixture(scope="module")
def plan_dir(tmp_path_factory):
    wd = tmp_path_factory.mktemp("trust_plan")
    copy_workflow(wd)
    return wd


@needs_snakemake
def test_duplicate_key_in_configfile_refused(plan_dir):
    (plan_dir / "dup.yaml").write_text("time:\n  step_s: 0.0005\n  step_s: 0.001\n")
    _refused(run_snakemake(plan_dir, "-n", "--", TARGET, configs=("config/config.yaml", "tiny.yaml", "dup.yaml"),
                           check=False), r"dup\.yaml: duplicate key 'step_s' at line 3, column 3")


@needs_snakemake
def test_unknown_study_refused_with_the_list(plan_dir):
    _refused(run_snakemake(plan_dir, "-n", "--", "results/studies/no_such_study/indicators.csv", check=False),
             r"unknown study 'no_such_study' \(no cases in the config\); the studies with cases: \[.*'reference'")


@needs_snakemake
def test_description_is_data_not_a_template(plan_dir):
    (plan_dir / "desc.yaml").write_text(yaml.safe_dump(
        {"studies": {"reference": {"description": "Reference {ground} $\\undefinedmacro$"}}}))
    res = run_snakemake(plan_dir, "-n", "--", TARGET, configs=("config/config.yaml", "tiny.yaml", "desc.yaml"))
    assert "plot_reference" in res.stdout


@needs_snakemake
def test_yaml_error_in_default_config_named_with_its_line(plan_dir, tmp_path):
    wd = tmp_path / "wd"
    shutil.copytree(plan_dir, wd)
    cfg = wd / "config" / "config.yaml"
    text = cfg.read_text()
    assert "\n  step_s: 5.0e-4 " in text
    cfg.write_text(text.replace("\n  step_s: 5.0e-4 ", "\n  step_s: [5.0e-4 "))
    line = text[:text.index("\n  step_s: 5.0e-4 ")].count("\n") + 2
    _refused(run_snakemake(wd, "-n", "--", TARGET, check=False,
                           configs=("tiny.yaml",)),   # the default read by the Snakefile
             rf"config/config\.yaml, line {line + 1}, column \d+: invalid YAML: while parsing a flow sequence "
             rf"\(from line {line}\)")
