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
from railvib.modalset import ModalSet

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
    with pytest.raises(h5io.StageFileError, match=rf"m\.h5 has been modified or damaged .*checksum of {re.escape(name)}"):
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
