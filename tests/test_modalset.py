"""ModalSet construction and its HDF5 stage files (railvib.modalset, railvib.h5io)."""
import h5py
import numpy as np
import pytest

from railvib import h5io
from railvib.modalset import ModalSet


def _ms(symmetric=False):
    rng = np.random.default_rng(3)
    n, ndof = 4, 7
    return ModalSet(freq_hz=np.array([0.0, 1.5, 2.5, 9.0]), shapes=rng.standard_normal((ndof, n)),
                    left_shapes=None if symmetric else rng.standard_normal((ndof, n)),
                    coords=rng.uniform(size=(ndof, 3)), component=np.arange(ndof) % 3,
                    groups={"rail": [0, 3], "interface": np.arange(4, 7)}, mass_kg=np.full(ndof, 2.0),
                    attrs=dict(provenance={"stage": "test", "config_hash": "abc"},
                               health={"modes_kept": 4}, note="x"))


@pytest.mark.parametrize("symmetric", [True, False])
def test_round_trip(tmp_path, symmetric):
    ms = _ms(symmetric)
    path = tmp_path / "modes.h5"
    ms.save(path)
    back = ModalSet.load(path)
    for name in ("freq_hz", "shapes", "coords", "component", "mass_kg"):
        np.testing.assert_array_equal(getattr(back, name), getattr(ms, name))
    if symmetric:
        assert back.left_shapes is None and back.left is back.shapes
    else:
        np.testing.assert_array_equal(back.left_shapes, ms.left_shapes)
    assert back.groups.keys() == ms.groups.keys()
    np.testing.assert_array_equal(back.group("interface"), [4, 5, 6])
    assert back.attrs["provenance"] == ms.attrs["provenance"]
    assert back.attrs["health"] == {"modes_kept": 4}
    assert back.attrs["note"] == "x"
    with h5py.File(path, "r") as h5:
        assert h5.attrs["kind"] == "ModalSet"
        assert "railvib_version" in h5.attrs


def test_no_temporary_file_left_and_failed_write_keeps_old(tmp_path):
    path = tmp_path / "modes.h5"
    _ms().save(path)
    before = path.read_bytes()
    with pytest.raises(RuntimeError, match="boom"):
        with h5io.atomic_h5(path) as h5:
            h5.create_dataset("x", data=[1])
            raise RuntimeError("boom")
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["modes.h5"]


def test_truncated_file_refused(tmp_path):
    path = tmp_path / "modes.h5"
    _ms().save(path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(h5io.StageFileError, match="truncated or foreign"):
        ModalSet.load(path)


def test_foreign_and_incomplete_files_refused(tmp_path):
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as h5:
        h5.create_dataset("freq_hz", data=[1.0])
    with pytest.raises(h5io.StageFileError, match="not a railvib stage file"):
        ModalSet.load(foreign)
    half = tmp_path / "half.h5"
    with h5py.File(half, "w") as h5:
        h5io.write_header(h5, "ModalSet")
    with pytest.raises(h5io.StageFileError, match="not completed"):
        ModalSet.load(half)
    other = tmp_path / "other.h5"
    with h5io.atomic_h5(other) as h5:
        h5io.write_header(h5, "DampedModalSet")
    with pytest.raises(h5io.StageFileError, match="holds kind 'DampedModalSet'"):
        ModalSet.load(other)
    missing = tmp_path / "missing.h5"
    with h5io.atomic_h5(missing) as h5:
        h5io.write_header(h5, "ModalSet")
    with pytest.raises(h5io.StageFileError, match="lacks dataset 'freq_hz'"):
        ModalSet.load(missing)
    with pytest.raises(h5io.StageFileError, match="does not exist"):
        ModalSet.load(tmp_path / "nope.h5")
    text = tmp_path / "text.h5"
    text.write_text("hello")
    with pytest.raises(h5io.StageFileError, match="not a readable HDF5"):
        ModalSet.load(text)


@pytest.mark.parametrize("change, match", [
    (dict(shapes=np.zeros((7, 3))), "columns but freq_hz"),
    (dict(coords=np.zeros((7, 2))), "coords must have shape"),
    (dict(component=np.full(7, 3)), "component must hold"),
    (dict(groups={"rail": [9]}), "group 'rail' indexes outside"),
    (dict(left_shapes=np.zeros((6, 4))), "left_shapes shape"),
    (dict(mass_kg=np.ones(3)), "mass_kg must have 7"),
])
def test_inconsistent_fields_rejected(change, match):
    with pytest.raises(ValueError, match=match):
        _ms().replace(**change)


def test_select_and_below_return_new_sets():
    ms = _ms()
    low = ms.below(2.0)
    assert low.n_modes == 2 and ms.n_modes == 4
    np.testing.assert_array_equal(low.left_shapes, ms.left_shapes[:, :2])
    with pytest.raises(KeyError, match="has \\['interface', 'rail'\\]"):
        ms.group("receivers")


def test_layer_id_is_derived_from_the_spec():
    import re

    from railvib import naming

    spec = naming.LayerSpec((25.0, 50.05, 3.0), (0.65, 0.65, 0.375), 1.5e8, 0.3, 2000.0, 100.0)
    text = naming.layer_id(spec)
    assert text == "L25x50.05x3_h0.65x0.65x0.375_E150000000_nu0.3_rho2000_f100"
    assert re.fullmatch(naming.LAYER_ID_RE, text)
    # numbers written as ints (YAML) give the same spec, id and stage section
    same = naming.LayerSpec([25, 50.05, 3], [0.65, 0.65, 0.375], 150000000, 0.3, 2000, 100)
    assert same == spec and naming.layer_id(same) == text and same.as_dict() == spec.as_dict()
    assert spec.material.shear_wave_speed_m_s == pytest.approx(169.84, rel=1e-4)
    held = naming.LayerSpec((25.0, 20.15, 4.0), (1.0, 1.0, 0.5), 1e9, 0.3, 2000.0, 73.8, 0, "sbp4", True)
    assert naming.layer_id(held) == "L25x20.15x4_h1x1x0.5_E1000000000_nu0.3_rho2000_f73.8_c0_sbp4_held"
    with pytest.raises(ValueError, match="held faces need fd_scheme 'sbp4'"):
        naming.layer_id(naming.LayerSpec((1, 1, 1), (0.2, 0.2, 0.2), 1e8, 0.3, 2000, 50, 0, "w-afda", True))
