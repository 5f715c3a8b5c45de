"""Tests of the configuration: presets, schema, cross checks, thesis tables, case merging."""

from __future__ import annotations

import copy
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from railvib.config import (
    DEFAULT_SCHEMA_PATH,
    KNOWN_TRAINS,
    RESOLUTION_KEYS,
    STUDY_NAMES,
    ConfigError,
    case_config,
    deep_merge,
    load_config,
    mesh_study_cases,
    shared_tables,
    study_cases,
    validate_config,
)
from config_edit import set_key

from railvib.material import Material

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "config" / "config.yaml"
THESIS = ROOT / "config" / "thesis.yaml"

MPA = 1.0e6
CM2 = 1.0e-4
CM4 = 1.0e-8


@pytest.fixture(scope="module")
def cfg_default():
    return load_config(DEFAULT)


@pytest.fixture(scope="module")
def cfg_thesis(cfg_default):
    """The thesis preset as the workflow sees it: the overlay config/thesis.yaml deep-merged
    over config/config.yaml (what Snakemake does with --configfile config/thesis.yaml)."""
    return validate_config(deep_merge(cfg_default, load_config(THESIS, validate=False)))


@pytest.fixture
def cfg(cfg_default):
    """A private copy of the default preset that a test may break."""
    return copy.deepcopy(cfg_default)


def approx(x, rel=1e-12):
    return pytest.approx(x, rel=rel, abs=0.0)


# --------------------------------------------------------------------------- presets


def test_both_presets_validate(cfg_default, cfg_thesis):
    assert validate_config(cfg_default) is cfg_default
    assert validate_config(cfg_thesis) is cfg_thesis
    assert cfg_default["preset"] == "default"
    assert cfg_thesis["preset"] == "thesis"


def test_only_resolution_sections_differ(cfg_default, cfg_thesis):
    assert set(cfg_default) == set(cfg_thesis)
    assert shared_tables(cfg_default) == shared_tables(cfg_thesis)
    differing = {k for k in cfg_default if cfg_default[k] != cfg_thesis[k]}
    assert differing <= set(RESOLUTION_KEYS)
    assert {"mesh_study", "ground_mesh", "track_mesh"} <= differing


def _leaves(node, path=()):
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _leaves(value, path + (key,))
    else:
        yield path, node


def test_thesis_overlay_holds_only_the_resolution_keys_it_changes(cfg_default):
    """Issue 24 item 7: config/thesis.yaml is an overlay; each of its values replaces a
    default of a resolution section (none repeats the default, none adds a key)."""
    overlay = load_config(THESIS, validate=False)
    assert overlay["preset"] == "thesis"
    assert set(overlay) <= set(RESOLUTION_KEYS), sorted(set(overlay) - set(RESOLUTION_KEYS))
    leaves = list(_leaves(overlay))
    assert len(leaves) >= 10
    for path, value in leaves:
        node = cfg_default
        for key in path:
            assert isinstance(node, dict) and key in node, f"{'.'.join(path)} is not a key of config/config.yaml"
            node = node[key]
        assert node != value, f"{'.'.join(path)} repeats the default's value {value!r}"


def test_shared_tables_exist_once():
    """Every key outside the resolution sections (the thesis' tables) is written in one
    config file only, config/config.yaml, so a table fixed there is fixed for every preset."""
    raw = {p.name: yaml.safe_load(p.read_text()) for p in sorted((ROOT / "config").glob("*.yaml"))}
    assert {"config.yaml", "thesis.yaml"} <= set(raw)
    shared = shared_tables(raw["config.yaml"])
    assert {"soils", "tracks", "studies", "reference", "receivers", "unevenness", "contact"} <= set(shared)
    for key in shared:
        holders = [name for name, cfg in raw.items() if key in cfg]
        assert holders == ["config.yaml"], (key, holders)


def test_thesis_preset_is_the_thesis_resolution(cfg_thesis):
    gm = cfg_thesis["ground_mesh"]
    assert (gm["size_x_m"], gm["size_y_m"], gm["spacing_m"]) == (25.0, 50.05, 0.65)  # Sec. 5.4, 5.7
    assert gm["nz_cells_per_layer"] == 8
    # cut-offs equal the thesis' limits (Sec. 5.7)
    lim = cfg_thesis["frequency_limits_hz"]
    for key, value in gm["f_max_hz"].items():
        assert value == lim[key]
    assert (lim["layer_1"], lim["other_layers"], lim["ground_coupling"], lim["ground_fixing"]) == (
        100.0, 110.0, 90.0, 89.0)
    # 38 x 77 cells (docs/wafda.md, grid layout: 74,070 DOFs for layer 1)
    nx, ny, nz = round(25.0 / 0.65), round(50.05 / 0.65), 8
    assert (nx, ny) == (38, 77)
    assert (nx + 1) * ny * nz + nx * (ny + 1) * nz + nx * ny * (nz + 1) == 74070
    ms = cfg_thesis["mesh_study"]
    assert ms["size_m"] == [25.0, 50.05, 2.0]  # Sec. 4.6
    assert (ms["youngs_modulus_pa"], ms["poisson_ratio"], ms["density_kg_m3"]) == (2.0e8, 0.3, 2000.0)
    assert min(ms["spacings_m"]) == 0.5 and max(ms["spacings_m"]) == 2.0
    assert {0.5, 0.8, 1.1, 2.0} <= set(ms["spacings_m"])  # the sizes the text names
    assert ms["nz_cells"] == 8 and ms["f_max_hz"] == 100.0
    assert cfg_thesis["track_mesh"]["element_size_m"] == 0.1  # Sec. 5.3


def test_default_preset_is_small(cfg_default):
    ms = cfg_default["mesh_study"]
    assert ms["size_m"] == [10.0, 20.0, 2.0]
    assert ms["spacings_m"] == [1.0, 1.25, 1.6, 2.0]
    assert ms["f_max_hz"] == 60.0
    gm = cfg_default["ground_mesh"]
    assert gm["size_x_m"] * gm["size_y_m"] <= 0.5 * 25.0 * 50.05
    assert gm["spacing_m"] >= 0.65
    assert gm["f_max_hz"]["ground_fixing"] <= 0.5 * 89.0
    assert cfg_default["solver"]["method"] == "auto"


def test_studies_enumerated_and_complete(cfg_default):
    schema = yaml.safe_load(DEFAULT_SCHEMA_PATH.read_text())
    assert schema["$schema"].endswith("2020-12/schema")
    assert "enum" not in schema["properties"]["studies"]["propertyNames"]   # listed once: railvib.studies
    assert tuple(cfg_default["studies"]) == STUDY_NAMES
    for study, case in study_cases(cfg_default):
        assert case.isidentifier() and case == case.lower()
        case_config(cfg_default, study, case)  # every case resolves


@pytest.mark.parametrize("key", ["results_dir", "logs_dir"])
def test_ignored_run_settings_refused(cfg, key):
    """Issue 23 item 10: results_dir and logs_dir were accepted and ignored."""
    cfg[key] = "elsewhere"
    with pytest.raises(ConfigError, match=rf"unknown key\(s\) '{key}'"):
        validate_config(cfg)


def test_config_module_imports_no_heavy_packages():
    code = (
        "import sys, railvib.config; "
        "bad = [m for m in ('numpy', 'scipy', 'h5py', 'matplotlib') if m in sys.modules]; "
        "sys.exit(1 if bad else 0)"
    )
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0


def test_snakemake_validate_accepts_presets_unchanged(cfg_default):
    snakemake_utils = pytest.importorskip("snakemake.utils")
    c = copy.deepcopy(cfg_default)
    snakemake_utils.validate(c, str(DEFAULT_SCHEMA_PATH))
    assert c == cfg_default  # no schema defaults leak into the config


# --------------------------------------------------------------------------- bad inputs


def _layer(i, key, value):
    def edit(c):
        c["soils"]["reference"]["layers"][i][key] = value
    return edit


def _set(path, value):
    def edit(c):
        set_key(c, path, value)
    return edit


def _add_study(c):
    c["studies"]["layer_thickness"] = {
        "section": "7.4", "figures": [], "description": "not in the thesis", "cases": {"a": {}}}


BAD = [
    ("negative thickness", _layer(0, "thickness_m", -3.0),
     r"soils\.reference\.layers\[0\]\.thickness_m = -3\.0.*> 0"),
    ("nu = 0.5", _layer(1, "poisson_ratio", 0.5),
     r"soils\.reference\.layers\[1\]\.poisson_ratio = 0\.5.*nu < 0\.5"),
    ("negative E", _layer(2, "youngs_modulus_pa", -1.0e9),
     r"soils\.reference\.layers\[2\]\.youngs_modulus_pa = -1000000000\.0"),
    ("zero density", _layer(0, "density_kg_m3", 0.0),
     r"soils\.reference\.layers\[0\]\.density_kg_m3 = 0\.0"),
    ("string E (1.0e9 pitfall)", _layer(0, "youngs_modulus_pa", "1.0e9"),
     r"soils\.reference\.layers\[0\]\.youngs_modulus_pa = '1\.0e9'.*write 1\.0e\+9"),
    ("mesh too coarse for f_max", _set(("ground_mesh", "spacing_m"), 3.0),
     r"ground_mesh\.spacing_m = 3\.0 .*too coarse.*V_S = .*points per shear wavelength"),
    ("cut-off too high for mesh", _set(("ground_mesh", "f_max_hz", "layer_1"), 200.0),
     r"too coarse.*ground_mesh\.f_max_hz\.layer_1 = 200\.0 Hz"),
    ("ppw raised", _set(("ground_mesh", "min_points_per_wavelength"), 5.0),
     r"min_points_per_wavelength = 5\.0"),
    ("nz_cells < 5", _set(("ground_mesh", "nz_cells_per_layer"), 4),
     r"ground_mesh\.nz_cells_per_layer = 4.*>= 5"),
    ("ties at every point on a lattice ground", lambda c: (set_key(c, ("ground_mesh", "track_ground_ties"), "all"),
                                                           set_key(c, ("ground_mesh", "ground_constraint_points"),
                                                                   "lattice")),
     r"ground_mesh\.track_ground_ties = all needs ground_mesh\.ground_constraint_points = all.*'lattice'.*"
     r"allowed: lattice"),
    ("mesh_study nz_cells < 5", _set(("mesh_study", "nz_cells"), 3),
     r"mesh_study\.nz_cells = 3"),
    ("unknown study", _add_study,
     r"studies: key 'layer_thickness' is not a known study; allowed: reference, validation_leuze_2012"),
    ("unknown train", _set(("studies", "vehicle_type", "cases", "tram", "train"), "maglev"),
     r"studies\.vehicle_type\.cases\.tram\.train = 'maglev': unknown train; known trains: thalys"),
    ("unknown reference train", _set(("reference", "train"), "tgv"),
     r"reference\.train = 'tgv': unknown train"),
    ("unknown override key", _set(("studies", "rail_pad_stiffness", "cases", "softer"),
                                  {"rail_pad_stifness": "softer"}),
     r"studies\.rail_pad_stiffness\.cases\.softer: unknown key\(s\) 'rail_pad_stifness'"),
    ("unknown table entry", _set(("studies", "rail_pad_stiffness", "cases", "softer"),
                                 {"rail_pad": "softest"}),
     r"studies\.rail_pad_stiffness\.cases\.softer\.rail_pad = 'softest': no such entry in "
     r"tracks\.rail_pads"),
    ("unknown soil", _set(("studies", "density", "cases", "rho_1800"), {"soil": "clay"}),
     r"studies\.density\.cases\.rho_1800\.soil = 'clay'"),
    ("bad soil_scale key", _set(("studies", "youngs_modulus", "cases", "softer"),
                                {"soil_scale": {"poisson": 0.8}}),
     r"studies\.youngs_modulus\.cases\.softer\.soil_scale: unknown key\(s\) 'poisson'"),
    ("unevenness class 7", _set(("reference", "unevenness_class"), 7),
     r"reference\.unevenness_class = 7.*1 \(poorest\) \.\.\. 6"),
    ("case label not an identifier", _set(("studies", "density", "cases", "Rho-1"), {}),
     r"studies\.density\.cases: key 'Rho-1' is not allowed"),
    ("reference_case is not the reference", _set(("studies", "density", "reference_case"), "rho_1800"),
     r"studies\.density\.reference_case = 'rho_1800'.*differs from the reference in soil"),
    ("trench shallower than layer 1", _set(("trenches", "width_1_0_m", "depth_m"), 2.0),
     r"trenches\.width_1_0_m\.depth_m = 2\.0.*soils\.reference\.layers\[0\]\.thickness_m = 3\.0"),
    ("receiver outside the ground", _set(("ground_mesh", "size_x_m"), 20.0),
     r"receivers\.distances_m\[8\] = 21\.0: outside the ground block"),
    ("unknown top-level key", _set(("meshstudy",), {}), r"unknown key\(s\) 'meshstudy'"),
    ("missing required key", lambda c: c["soils"]["reference"]["layers"][0].pop("density_kg_m3"),
     r"soils\.reference\.layers\[0\]: 'density_kg_m3' is a required property"),
    ("fixing above coupling", _set(("ground_mesh", "f_max_hz", "ground_fixing"), 59.0),
     r"ground_mesh\.f_max_hz\.ground_fixing = 59\.0: allowed <= ground_mesh\.f_max_hz\.ground_coupling"),
    ("time step too large", _set(("time", "step_s"), 0.005),
     r"time\.step_s = 0\.005: too large"),
    ("section not a string", _set(("studies", "density", "section"), 7.43),
     r"studies\.density\.section = 7\.43: 7\.43 is not of type 'string'"),
]


@pytest.mark.parametrize("label, edit, pattern", BAD, ids=[b[0] for b in BAD])
def test_bad_input_rejected(cfg, label, edit, pattern):
    edit(cfg)
    with pytest.raises(ConfigError, match=pattern):
        validate_config(cfg)


def test_yaml_string_exponent_in_file(tmp_path):
    text = DEFAULT.read_text()
    assert "youngs_modulus_pa: 1.5e+8" in text
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("youngs_modulus_pa: 1.5e+8", "youngs_modulus_pa: 1.5e8", 1))
    with pytest.raises(ConfigError, match=r"youngs_modulus_pa = '1\.5e8'.*write 1\.5e\+8"):
        load_config(bad)


def test_duplicate_yaml_key_rejected(tmp_path):
    text = DEFAULT.read_text().replace(
        "  step_s: 5.0e-4", "  step_s: 5.0e-4\n  step_s: 1.0e-3", 1)
    bad = tmp_path / "dup.yaml"
    bad.write_text(text)
    with pytest.raises(ConfigError, match=r"duplicate key 'step_s'"):
        load_config(bad)


def test_no_numeric_strings_in_presets():
    """Every value that looks like a number is a number (guards the 1.0e9 pitfall)."""
    num = __import__("re").compile(r"^[+-]?\d+(\.\d*)?([eE][+-]?\d+)?$")
    allowed_strings = {"section"}  # thesis section numbers such as "4.6" are strings

    def walk(node, key=None):
        if isinstance(node, dict):
            for k, v in node.items():
                yield from walk(v, k)
        elif isinstance(node, list):
            for v in node:
                yield from walk(v, key)
        elif isinstance(node, str) and num.match(node) and key not in allowed_strings:
            yield key, node

    for path in (DEFAULT, THESIS):
        assert list(walk(yaml.safe_load(path.read_text()))) == []


# --------------------------------------------------------------------------- thesis tables


def _layers(cfg, soil, key):
    return [layer[key] for layer in cfg["soils"][soil]["layers"]]


def test_table_7_3_reference_soil(cfg_default):
    assert _layers(cfg_default, "reference", "thickness_m") == [3.0, 3.0, 4.0]
    assert _layers(cfg_default, "reference", "youngs_modulus_pa") == [150 * MPA, 300 * MPA, 1000 * MPA]
    assert _layers(cfg_default, "reference", "poisson_ratio") == [0.3, 0.3, 0.3]
    assert _layers(cfg_default, "reference", "density_kg_m3") == [2000.0] * 3
    assert _layers(cfg_default, "reference", "rayleigh_beta_s") == [0.0004] * 3


def test_table_6_1_leuze_soil(cfg_default):
    assert _layers(cfg_default, "leuze_2012", "thickness_m") == [3.8, 5.2, 6.0]
    assert _layers(cfg_default, "leuze_2012", "youngs_modulus_pa") == [115 * MPA, 450 * MPA, 1200 * MPA]
    assert _layers(cfg_default, "leuze_2012", "density_kg_m3") == [2000.0] * 3
    prof = cfg_default["soils"]["leuze_2012"]["original_profile"]
    assert [p["shear_wave_speed_m_s"] for p in prof] == [142.0, 162.0, 157.0, 280.0, 330.0, 598.0]
    assert [p["p_wave_speed_m_s"] for p in prof] == [280.0, 280.0, 280.0, 520.0, 520.0, 940.0]
    # the approximation's layers 1 and 2 span the original sub-layers
    thick = [p["thickness_m"] for p in prof]
    assert sum(thick[:3]) == approx(3.8) and sum(thick[3:5]) == approx(5.2) and thick[5] is None


def test_table_6_5_mevergnies_soil(cfg_default):
    assert _layers(cfg_default, "mevergnies_2005", "thickness_m") == [2.7, 3.9, 8.4]
    assert _layers(cfg_default, "mevergnies_2005", "youngs_modulus_pa") == [129 * MPA, 227 * MPA, 659 * MPA]
    assert _layers(cfg_default, "mevergnies_2005", "density_kg_m3") == [1600.0, 2000.0, 2000.0]
    # E = 2 (1 + nu) rho V_S^2 reproduces the tabulated moduli within 1 %
    prof = cfg_default["soils"]["mevergnies_2005"]["original_profile"]
    for layer, p in zip(cfg_default["soils"]["mevergnies_2005"]["layers"], prof):
        vs = Material.from_mapping(layer).shear_wave_speed_m_s
        assert vs == pytest.approx(p["shear_wave_speed_m_s"], rel=0.01)


def test_table_7_13_youngs_modulus_study(cfg_default):
    cases = cfg_default["studies"]["youngs_modulus"]["cases"]
    assert list(cases) == ["softer", "reference", "stiffer", "stiffest"]
    table_7_13 = {  # MPa, layers 1-3
        "softer": [120, 240, 800],
        "reference": [150, 300, 1000],
        "stiffer": [180, 360, 1200],
        "stiffest": [225, 450, 1500],
    }
    scales = {c: (cases[c].get("soil_scale") or {}).get("youngs_modulus_pa", 1.0) for c in cases}
    assert scales == {"softer": 0.8, "reference": 1.0, "stiffer": 1.2, "stiffest": 1.5}
    for case, moduli in table_7_13.items():
        res = case_config(cfg_default, "youngs_modulus", case)["case"]["soil"]["layers"]
        assert [layer["youngs_modulus_pa"] for layer in res] == [approx(e * MPA) for e in moduli]
        assert [layer["thickness_m"] for layer in res] == [3.0, 3.0, 4.0]


def test_ground_property_studies(cfg_default):
    def values(study, key):
        return {
            case: [l[key] for l in case_config(cfg_default, study, case)["case"]["soil"]["layers"]]
            for case in cfg_default["studies"][study]["cases"]
        }
    assert values("poisson_ratio", "poisson_ratio") == {  # Sec. 7.4.2
        "nu_0_25": [0.25] * 3, "reference": [0.3] * 3, "nu_0_35": [0.35] * 3, "nu_0_40": [0.40] * 3}
    assert values("density", "density_kg_m3") == {  # Sec. 7.4.3
        "rho_1800": [1800.0] * 3, "reference": [2000.0] * 3,
        "rho_2200": [2200.0] * 3, "rho_2400": [2400.0] * 3}
    assert values("damping_ratio", "rayleigh_beta_s") == {  # Sec. 7.4.4
        "beta_0_0002_s": [0.0002] * 3, "beta_0_0003_s": [0.0003] * 3,
        "reference": [0.0004] * 3, "beta_0_0005_s": [0.0005] * 3}


def test_tables_7_1_and_7_2_reference_track(cfg_default):
    t = cfg_default["tracks"]["layouts"]["reference"]
    assert (t["rail"]["youngs_modulus_pa"], t["rail"]["poisson_ratio"], t["rail"]["density_kg_m3"]) == (
        210000 * MPA, 0.25, 7900.0)
    assert t["rail"]["area_m2"] == approx(76.70 * CM2)
    assert t["rail"]["second_moment_m4"] == approx(3038.3 * CM4)
    assert t["rail_pad"] == {"stiffness_n_m": 90e6, "damping_n_s_m": 30e3, "thickness_m": 0.010}
    s = t["sleeper"]
    assert (s["height_m"], s["width_m"], s["length_m"], s["spacing_m"]) == (0.200, 2.400, 0.240, 0.650)
    assert (s["youngs_modulus_pa"], s["poisson_ratio"], s["density_kg_m3"]) == (30000 * MPA, 0.4, 2600.0)
    geometry = {k: (t[k]["height_m"], t[k]["top_width_m"], t[k]["bottom_width_m"])
                for k in ("ballast", "subballast", "subgrade")}
    assert geometry == {"ballast": (0.3, 3.0, 3.96), "subballast": (0.3, 3.96, 4.92),
                        "subgrade": (0.4, 4.92, 6.2)}
    moduli = {k: (t[k]["youngs_modulus_pa"], t[k]["poisson_ratio"], t[k]["density_kg_m3"])
              for k in ("ballast", "subballast", "subgrade")}
    assert moduli == {"ballast": (80 * MPA, 0.35, 2000.0), "subballast": (200 * MPA, 0.35, 2000.0),
                      "subgrade": (120 * MPA, 0.35, 2000.0)}
    assert t["rayleigh_beta_s"] == 0.0004 and t["gauge_m"] == 1.435


def test_tables_6_2_and_6_3_validation_track(cfg_default):
    t = cfg_default["tracks"]["layouts"]["validation"]
    assert t["rail"]["area_m2"] == approx(76.70 * CM2)
    assert t["rail_pad"] == {"stiffness_n_m": 120e6, "damping_n_s_m": 4e3, "thickness_m": 0.010}
    s = t["sleeper"]
    assert (s["height_m"], s["width_m"], s["length_m"], s["spacing_m"]) == (0.205, 2.5, 0.285, 0.6)
    assert s["density_kg_m3"] == 2054.0
    geometry = {k: (t[k]["height_m"], t[k]["top_width_m"], t[k]["bottom_width_m"])
                for k in ("ballast", "subballast", "subgrade")}
    assert geometry == {"ballast": (0.3, 3.12, 4.12), "subballast": (0.2, 4.12, 4.92),
                        "subgrade": (0.5, 4.92, 6.62)}
    moduli = {k: (t[k]["youngs_modulus_pa"], t[k]["density_kg_m3"]) for k in ("ballast", "subballast", "subgrade")}
    assert moduli == {"ballast": (100 * MPA, 1800.0), "subballast": (300 * MPA, 2200.0),
                      "subgrade": (127 * MPA, 2100.0)}


def test_table_7_9_rail_profiles(cfg_default):
    p = cfg_default["tracks"]["rail_profiles"]
    assert {k: v["area_m2"] for k, v in p.items()} == {
        "uic_50": approx(63.54 * CM2), "uic_54": approx(68.86 * CM2), "uic_60": approx(76.70 * CM2)}
    assert {k: v["second_moment_m4"] for k, v in p.items()} == {
        "uic_50": approx(1940 * CM4), "uic_54": approx(2127 * CM4), "uic_60": approx(3038.3 * CM4)}
    # the layouts' rail (Tables 6-2, 7-2) is the UIC 60 of Table 7-9
    for layout in cfg_default["tracks"]["layouts"].values():
        name = layout["rail"]["profile"]
        assert layout["rail"]["area_m2"] == p[name]["area_m2"]
        assert layout["rail"]["second_moment_m4"] == p[name]["second_moment_m4"]


def test_table_7_10_rail_pads(cfg_default):
    pads = cfg_default["tracks"]["rail_pads"]
    assert {k: (v["stiffness_n_m"], v["damping_n_s_m"], v["thickness_m"]) for k, v in pads.items()} == {
        "softer": (60e6, 52e3, 0.010), "reference": (90e6, 30e3, 0.010), "stiffer": (180e6, 28e3, 0.010)}
    assert pads["reference"] == cfg_default["tracks"]["layouts"]["reference"]["rail_pad"]  # = Table 7-2


def test_sleeper_spacing_study(cfg_default):
    got = {c: case_config(cfg_default, "sleeper_spacing", c)["case"]["track"]["sleeper"]["spacing_m"]
           for c in cfg_default["studies"]["sleeper_spacing"]["cases"]}
    assert got == {"spacing_0_60_m": 0.60, "spacing_0_65_m": 0.65, "spacing_0_72_m": 0.72}  # Sec. 7.3.4


def test_table_7_11_substructure(cfg_default):
    sub = cfg_default["tracks"]["substructure_moduli"]
    got = {k: tuple(v[p]["youngs_modulus_pa"] for p in ("ballast", "subballast", "subgrade"))
           for k, v in sub.items()}
    assert got == {"softer": (40 * MPA, 100 * MPA, 60 * MPA), "reference": (80 * MPA, 200 * MPA, 120 * MPA),
                   "stiffer": (160 * MPA, 400 * MPA, 240 * MPA)}
    ref = cfg_default["tracks"]["layouts"]["reference"]
    assert got["reference"] == tuple(ref[p]["youngs_modulus_pa"] for p in ("ballast", "subballast", "subgrade"))


def test_table_7_12_embankments(cfg_default):
    emb = cfg_default["tracks"]["embankments"]
    assert {k: v["youngs_modulus_pa"] for k, v in emb.items()} == {
        "soft": 75 * MPA, "medium": 150 * MPA, "stiff": 300 * MPA}
    for e in emb.values():
        assert (e["height_m"], e["top_width_m"], e["bottom_width_m"], e["slope_deg"]) == (3.0, 7.0, 17.4, 30.0)
    # "medium embankment material being the same as the material of top soil layer"
    top = cfg_default["soils"]["reference"]["layers"][0]
    assert emb["medium"]["youngs_modulus_pa"] == top["youngs_modulus_pa"]


def test_tables_8_1_and_8_2_mitigation(cfg_default):
    usp = cfg_default["tracks"]["under_sleeper_pads"]
    assert {k: (v["stiffness_n_m"], v["damping_n_s_m"], v["thickness_m"]) for k, v in usp.items()} == {
        "soft": (28.8e6, 1.44e6, 0.010), "medium": (57.6e6, 2.88e6, 0.010), "stiff": (115.2e6, 5.76e6, 0.010)}
    ubm = cfg_default["tracks"]["under_ballast_mats"]
    assert {k: (v["stiffness_n_m"], v["damping_n_s_m"], v["thickness_m"]) for k, v in ubm.items()} == {
        "soft": (1485e6, 7.4e6, 0.010), "medium": (2970e6, 14.9e6, 0.010), "stiff": (4950e6, 24.8e6, 0.010)}


def test_sec_8_3_trenches(cfg_default):
    tr = cfg_default["trenches"]
    assert {k: (v["centre_distance_m"], v["depth_m"], v["width_m"]) for k, v in tr.items()} == {
        "width_1_0_m": (10.5, 3.0, 1.0), "width_2_0_m": (10.5, 3.0, 2.0)}
    assert tr["width_1_0_m"]["thesis_block_widths_m"] == [10.0, 14.0]
    assert tr["width_2_0_m"]["thesis_block_widths_m"] == [9.5, 13.5]
    for t in tr.values():  # blocks + trench fill the thesis' 25 m wide ground
        assert sum(t["thesis_block_widths_m"]) + t["width_m"] == approx(25.0)


def test_scalar_inputs(cfg_default):
    assert cfg_default["time"] == {"step_s": 0.0005, "duration_s": 9.0}  # Sec. 5.6
    assert cfg_default["receivers"]["distances_m"][0] == 5.0  # Ch. 7: 5 to 21 m
    assert cfg_default["receivers"]["distances_m"][-1] == 21.0
    assert {7.0, 9.0, 11.0, 15.0, 17.0} <= set(cfg_default["receivers"]["distances_m"])
    ref = cfg_default["reference"]  # Sec. 7.1
    assert (ref["train"], ref["speed_km_h"], ref["unevenness_class"], ref["soil"], ref["track"]) == (
        "thalys", 100.0, 3, "reference", "reference")
    classes = cfg_default["unevenness"]["classes"]
    assert [classes[f"class_{i}"]["a_v_m2_rad_per_m"] for i in range(1, 7)] == [
        approx(a * 1e-4) for a in (1.2107, 1.0181, 0.6816, 0.5376, 0.2095, 0.0339)]
    assert cfg_default["indicators"]["kb_f"]["highpass_f0_hz"] == 5.6
    assert cfg_default["indicators"]["kb_f"]["tau_s"] == 0.125
    assert cfg_default["trains"] == {}


def test_chapter_6_to_8_studies(cfg_default):
    s = cfg_default["studies"]
    trains = [case_config(cfg_default, "vehicle_type", c)["case"]["train"] for c in s["vehicle_type"]["cases"]]
    assert trains == ["thalys", "eurostar", "ice", "freight", "tram"]
    assert set(trains) == set(KNOWN_TRAINS)
    speeds = [case_config(cfg_default, "vehicle_speed", c)["case"]["speed_km_h"] for c in s["vehicle_speed"]["cases"]]
    assert speeds == [50.0, 100.0, 150.0, 200.0, 250.0]
    assert [case_config(cfg_default, "rail_unevenness", c)["case"]["unevenness"]["track_class"]
            for c in s["rail_unevenness"]["cases"]] == [1, 3, 6]
    leuze = case_config(cfg_default, "validation_leuze_2012", "thalys_299_km_h")["case"]
    assert (leuze["speed_km_h"], leuze["soil"]["name"], leuze["track"]["name"]) == (299.0, "leuze_2012", "validation")
    mev = case_config(cfg_default, "validation_mevergnies_2005", "thalys_300_km_h")["case"]
    assert (mev["speed_km_h"], mev["unevenness"]["track_class"], mev["soil"]["name"]) == (300.0, 6, "mevergnies_2005")
    assert s["mesh_size"]["section"] == "4.6" and s["mesh_size"]["cases"] == {}
    for study in STUDY_NAMES:
        assert s[study]["figures"], study


# --------------------------------------------------------------------------- case_config


def test_deep_merge():
    base = {"a": 1, "b": {"c": 2, "d": [1, 2]}, "e": None}
    over = {"b": {"c": 3, "d": [9]}, "e": {"f": 1}}
    merged = deep_merge(base, over)
    assert merged == {"a": 1, "b": {"c": 3, "d": [9]}, "e": {"f": 1}}
    assert base == {"a": 1, "b": {"c": 2, "d": [1, 2]}, "e": None}


def test_case_config_reference_case(cfg_default):
    before = copy.deepcopy(cfg_default)
    out = case_config(cfg_default, "reference", "reference")
    assert cfg_default == before  # input untouched
    assert out["reference"] == cfg_default["reference"]
    case = out["case"]
    assert (case["study"], case["case"], case["section"]) == ("reference", "reference", "7.1")
    assert case["soil"]["layers"] == cfg_default["soils"]["reference"]["layers"]
    assert case["track"]["rail_pad"] == cfg_default["tracks"]["layouts"]["reference"]["rail_pad"]
    assert case["track"]["embankment"] is None and case["trench"] is None
    assert case["speed_m_s"] == approx(100.0 / 3.6)
    assert case["unevenness"]["a_v_m2_rad_per_m"] == approx(0.6816e-4)


def test_case_config_merges_overrides(cfg_default):
    before = copy.deepcopy(cfg_default)
    soft = case_config(cfg_default, "youngs_modulus", "softer")
    assert soft["reference"]["soil_scale"] == {"youngs_modulus_pa": 0.8}
    assert soft["reference"]["train"] == "thalys"  # untouched keys kept
    layers = soft["case"]["soil"]["layers"]
    assert [l["density_kg_m3"] for l in layers] == [2000.0] * 3
    assert cfg_default == before  # the config's own tables were not scaled in place
    assert cfg_default["soils"]["reference"]["layers"][0]["youngs_modulus_pa"] == 150 * MPA

    pad = case_config(cfg_default, "rail_pad_stiffness", "softer")["case"]["track"]
    assert pad["rail_pad"] == {"stiffness_n_m": 60e6, "damping_n_s_m": 52e3, "thickness_m": 0.010}
    assert pad["sleeper"]["spacing_m"] == 0.65

    uic50 = case_config(cfg_default, "rail_profile", "uic_50")["case"]["track"]["rail"]
    assert (uic50["profile"], uic50["area_m2"], uic50["youngs_modulus_pa"]) == ("uic_50", 63.54 * CM2, 2.1e11)

    stiff = case_config(cfg_default, "track_stiffness", "stiffer")["case"]["track"]
    assert stiff["ballast"]["youngs_modulus_pa"] == 160 * MPA
    assert stiff["ballast"]["height_m"] == 0.3  # deep merge keeps the geometry

    emb = case_config(cfg_default, "embankment", "soft")["case"]["track"]["embankment"]
    assert (emb["name"], emb["youngs_modulus_pa"]) == ("soft", 75 * MPA)

    usp = case_config(cfg_default, "under_sleeper_pad", "stiff")["case"]["track"]["under_sleeper_pad"]
    assert usp["stiffness_n_m"] == 115.2e6
    ubm = case_config(cfg_default, "under_ballast_mat", "medium")["case"]["track"]["under_ballast_mat"]
    assert ubm["stiffness_n_m"] == 2970e6

    trench = case_config(cfg_default, "trench", "width_2_0_m")["case"]["trench"]
    assert (trench["name"], trench["width_m"], trench["depth_m"]) == ("width_2_0_m", 2.0, 3.0)

    leuze = case_config(cfg_default, "validation_leuze_2012", "thalys_299_km_h")
    assert leuze["case"]["track"]["rail_pad"]["stiffness_n_m"] == 120e6  # validation track's own pad
    assert leuze["case"]["soil"]["layers"][1]["thickness_m"] == 5.2


def test_case_config_unknown_names(cfg_default):
    with pytest.raises(ConfigError, match=r"studies\.layer_thickness: unknown study"):
        case_config(cfg_default, "layer_thickness", "reference")
    with pytest.raises(ConfigError, match=r"studies\.density\.cases\.rho_9999: unknown case"):
        case_config(cfg_default, "density", "rho_9999")
    with pytest.raises(ConfigError, match=r"cases come from mesh_study"):
        case_config(cfg_default, "mesh_size", "h_1_00_m")


def test_mesh_study_cases(cfg_default, cfg_thesis):
    assert mesh_study_cases(cfg_default) == {"h_1_00_m": 1.0, "h_1_25_m": 1.25, "h_1_60_m": 1.6, "h_2_00_m": 2.0}
    assert list(mesh_study_cases(cfg_thesis))[0] == "h_0_50_m"


_SOURCE = '''"""Module docstring."""

SCALE = 2.0   # a comment


def double(x):
    """Twice x."""
    return SCALE * x


class Holder:
    """A class."""

    def value(self):
        "Its value."
        return double(
            1.0)
'''


@pytest.mark.parametrize("edit, changes", [
    (lambda s: s.replace("# a comment", "# another comment"), False),
    (lambda s: s.replace('"""Twice x."""', '"""Twice x, in the same unit."""'), False),
    (lambda s: s.replace('"Its value."', '"""Its value,\n        on two lines."""'), False),
    (lambda s: s.replace("double(\n            1.0)", "double(1.0)"), False),
    (lambda s: s.replace("\n\nclass", "\n\n\nclass"), False),
    (lambda s: s.replace("SCALE = 2.0", "SCALE = 2.5"), True),
    (lambda s: s.replace("return SCALE * x", "return x * SCALE"), True),
    (lambda s: s.replace('"""Twice x."""\n', ""), False),
    (lambda s: s.replace('    def value(self):\n        "Its value."\n        return double(\n            1.0)\n',
                         '    def value(self):\n        "Its value."\n'), True),
])
def test_code_digest_ignores_comments_and_docstrings_only(tmp_path, edit, changes):
    """Stage code hashes (workflow/rules/common.smk): a comment, docstring or layout
    edit reruns nothing; any change to what the code does reruns the stage."""
    from railvib import naming

    path = tmp_path / "mod.py"
    path.write_text(_SOURCE)
    before = naming.code_digest([path])
    edited = edit(_SOURCE)
    assert edited != _SOURCE
    path.write_text(edited)
    assert (naming.code_digest([path]) != before) is changes


def test_code_digest_names_a_broken_file(tmp_path):
    from railvib import naming

    path = tmp_path / "broken.py"
    path.write_text("def f(:\n    pass\n")
    with pytest.raises(SyntaxError, match="broken.py"):
        naming.code_digest([path])
