"""Configuration: loading, validation and per-case resolution.

The configuration (``config/config.yaml``, the small DEFAULT preset, with
``config/thesis.yaml``, the thesis' own resolution, an overlay deep-merged over it by
Snakemake's ``--configfile``) carries every input table of the thesis; its layout is
documented at the top of ``config/config.yaml`` and in
``workflow/schemas/config.schema.yaml``.

Snakemake imports this module while it parses the workflow, so it must stay cheap:
only the standard library, PyYAML and jsonschema (no numpy, scipy, h5py, matplotlib).

Public API
----------
``load_config(path)``
    Read a YAML config (rejecting duplicate keys) and validate it.
``validate_config(cfg, schema_path=None)``
    JSON Schema validation followed by the cross-field checks JSON Schema cannot
    express. Raises :class:`ConfigError` naming the key path, the offending value
    and what is allowed.
``case_config(cfg, study, case)``
    The config of one study case: ``reference`` deep-merged with the case's
    overrides, plus a ``case`` block with the resolved soil layers, track, trench,
    train, speed and unevenness that the stages consume.
``study_cases(cfg)``, ``mesh_study_cases(cfg)``, ``shared_tables(cfg)``
    Helpers for the workflow and the tests.

Cross-field checks (``validate_config``)
----------------------------------------
* Mesh resolution: every layer of every soil, and of every case's modified soil,
  must have ``h <= V_S / (ppw f_max)`` with ``V_S = sqrt(E / (2 (1 + nu) rho))``
  (:class:`railvib.material.Material`),
  ``h`` the larger of the in-plane grid spacing (``size / round(size / spacing)``)
  and the layer's vertical spacing (``thickness / nz_cells_per_layer``), ``f_max``
  the layer's mode cut-off (``layer_1`` for the top layer, ``other_layers`` below)
  and ``ppw = ground_mesh.min_points_per_wavelength`` (default 2.0). The finest
  ``mesh_study`` spacing and the track FE element size (softest track material at
  ``track_mesh.f_max_hz``) are checked the same way. The coarser mesh-study spacings
  are deliberately under-resolved (Sec. 4.6) and are not checked.
* ``nz_cells`` / ``nz_cells_per_layer`` >= 5: the one-sided boundary stencils of
  Eqs. (199)-(202) span five points.
* Mode cut-offs ordered: ground_fixing <= ground_coupling <= layer cut-offs,
  track_ground_coupling <= ground_fixing, track modes >= track_ground_coupling;
  at least 10 time steps per period of the highest coupled mode.
* Study overrides name only keys of ``reference`` and only existing table entries;
  trains are among {thalys, eurostar, ice, freight, tram} (and in ``trains`` once
  that is filled); a study's ``reference_case`` resolves to the reference.
* Geometry: receivers inside the ground block; trench inside the block and as deep
  as the first soil layer (Sec. 8.3 splits that layer); trench block widths agree
  with its position; embankment slope agrees with its widths; sleepers shorter
  than their spacing.
* ``response_health.max_contact_omega_h`` above ``response_health.substep_omega_h``
  (the resolution the sub-steps are chosen for), else every passage would fail.
* Strings where numbers are expected (YAML reads ``1.0e9`` as a string) are
  reported with the fix (``1.0e+9``).

The schema and cross-field checks are implemented in :mod:`railvib.configcheck`.
"""

from __future__ import annotations

import copy
import functools
from pathlib import Path
from typing import Any, Mapping

import yaml

from railvib.studies import STUDY_NAMES  # the one list of studies (standard library only)

__all__ = [
    "ConfigError",
    "DEFAULT_SCHEMA_PATH",
    "KNOWN_TRAINS",
    "RESOLUTION_KEYS",
    "RUN_KEYS",
    "STUDY_NAMES",
    "RUN_IN_M",
    "case_config",
    "check_config_files",
    "deep_merge",
    "grid_spacing",
    "load_config",
    "mesh_study_cases",
    "passage",
    "resolve_case",
    "response_health",
    "shared_tables",
    "study_cases",
    "train_axle_positions",
    "validate_config",
]

DEFAULT_SCHEMA_PATH = Path(__file__).parents[1] / "workflow/schemas/config.schema.yaml"

#: Train names the studies may use (Tables 6-4, 7-4 ... 7-7).
KNOWN_TRAINS = ("thalys", "eurostar", "ice", "freight", "tram")

#: Top-level sections that may differ between presets (the only ones the overlay
#: config/thesis.yaml holds); everything else is a shared thesis table, written once in
#: config/config.yaml.
RESOLUTION_KEYS = ("preset", "mesh_study", "ground_mesh", "track_mesh", "solver")

#: Optional run settings (not thesis data), also excluded from the shared tables. None:
#: the stage files are always under results/ and the logs under logs/ (the former
#: results_dir and logs_dir keys were accepted and ignored, so they were removed).
RUN_KEYS: tuple = ()

DEFAULT_MIN_POINTS_PER_WAVELENGTH = 2.0

#: The first axle starts this far before the model (y = 0): the unevenness fades in over
#: its first half, so every run starts in static equilibrium (railvib.response.simulate).
RUN_IN_M = 10.0
#: Default of time.max_response_memory_mb: what the response's time histories may take.
DEFAULT_MAX_RESPONSE_MEMORY_MB = 4000.0
#: Receivers at least this many ground cells from a fixed end (y = 0, y = L_y).
MIN_CELLS_FROM_FIXED_END = 2
#: A layer's vertical cell at least this fraction of the in-plane spacing.
MIN_CELL_ASPECT = 0.1
MIN_NZ_CELLS = 5
MIN_STEPS_PER_PERIOD = 10.0

# reference key -> (table path in the config, description) for named selections
_SELECTIONS = {
    "soil": (("soils",), "soils"),
    "track": (("tracks", "layouts"), "tracks.layouts"),
    "rail_profile": (("tracks", "rail_profiles"), "tracks.rail_profiles (Table 7-9)"),
    "rail_pad": (("tracks", "rail_pads"), "tracks.rail_pads (Table 7-10)"),
    "substructure": (("tracks", "substructure_moduli"), "tracks.substructure_moduli (Table 7-11)"),
    "embankment": (("tracks", "embankments"), "tracks.embankments (Table 7-12)"),
    "under_sleeper_pad": (("tracks", "under_sleeper_pads"), "tracks.under_sleeper_pads (Table 8-1)"),
    "under_ballast_mat": (("tracks", "under_ballast_mats"), "tracks.under_ballast_mats (Table 8-2)"),
    "trench": (("trenches",), "trenches (Sec. 8.3)"),
}
_NULLABLE_SELECTIONS = {
    "rail_profile",
    "rail_pad",
    "substructure",
    "embankment",
    "under_sleeper_pad",
    "under_ballast_mat",
    "trench",
}
_SCALABLE_LAYER_KEYS = ("thickness_m", "youngs_modulus_pa", "density_kg_m3", "rayleigh_beta_s")
_SETTABLE_LAYER_KEYS = _SCALABLE_LAYER_KEYS + ("poisson_ratio",)


class ConfigError(ValueError):
    """An invalid configuration; the message names key path, value and what is allowed."""


# ----------------------------------------------------------------------------- YAML


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that rejects duplicate mapping keys (a silent transcription hazard)."""


def _construct_unique_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode, deep: bool = False):
    loader.flatten_mapping(node)
    mapping: dict = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in mapping:
            raise ConfigError(
                f"duplicate key {key!r} at line {key_node.start_mark.line + 1}, column "
                f"{key_node.start_mark.column + 1} (first defined earlier in the same mapping)"
            )
        mapping[key] = loader.construct_object(value_node, deep=deep)
    return mapping


_UniqueKeyLoader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_unique_mapping
)


def load_yaml(path: Path) -> Any:
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"cannot read config file {path}: {exc}") from exc
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 (SafeLoader subclass)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f", line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        ctx, cmark = getattr(exc, "context", None), getattr(exc, "context_mark", None)
        if ctx and cmark is not None and mark is not None and cmark.line != mark.line:
            ctx = f"{ctx} (from line {cmark.line + 1})"
        what = " ".join(str(x) for x in (ctx, getattr(exc, "problem", None)) if x)
        raise ConfigError(f"{path}{where}: invalid YAML: {what or exc}") from exc


_CHECKED_FILES: set = set()


def check_config_files(paths) -> None:
    """Read each YAML config file with the project's loader: a duplicate key, a YAML error
    or a file that is empty or not a mapping raises :class:`ConfigError` naming the file
    and the line. Snakemake loads ``--configfile`` files itself (the last of two equal
    keys wins there); the workflow calls this on ``workflow.configfiles``."""
    for path in paths:
        path = Path(path)
        try:
            st = path.stat()
            key = (str(path.resolve()), st.st_mtime_ns, st.st_size)
        except OSError:
            key = None
        if key in _CHECKED_FILES:
            continue                       # read once per parse (the Snakefile and common.smk both ask)
        data = load_yaml(path)
        if not isinstance(data, dict):
            raise ConfigError(f"{path}: a config file must be a mapping of keys at the top level; got "
                              f"{'an empty file' if data is None else type(data).__name__}")
        if key is not None:
            _CHECKED_FILES.add(key)


def load_config(path: str | Path, *, validate: bool = True) -> dict:
    """Read a YAML configuration file; validate it unless ``validate=False``."""
    path = Path(path)
    cfg = load_yaml(path)
    if not isinstance(cfg, dict):
        raise ConfigError(f"{path}: the top level must be a mapping, got {type(cfg).__name__}")
    if validate:
        try:
            validate_config(cfg)
        except ConfigError as exc:
            raise ConfigError(f"{path}: {exc}") from None
    return cfg


# ----------------------------------------------------------------------------- helpers


def deep_merge(base: Mapping, override: Mapping) -> dict:
    """Return ``base`` updated recursively by ``override`` (inputs are not modified).

    Mappings merge key by key; any other value (scalars, lists, None) replaces.
    """
    out = copy.deepcopy(dict(base))
    for key, value in override.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def grid_spacing(size_m: float, spacing_m: float) -> float:
    """Actual spacing when ``size_m`` is cut into ``round(size / spacing)`` cells (>= 1)."""
    n = max(1, round(size_m / spacing_m))
    return size_m / n


def shared_tables(cfg: Mapping) -> dict:
    """The config without its resolution sections and run settings (identical across presets)."""
    return {k: v for k, v in cfg.items() if k not in RESOLUTION_KEYS and k not in RUN_KEYS}


def study_cases(cfg: Mapping) -> list[tuple[str, str]]:
    """All ``(study, case)`` pairs with explicit cases, in config order."""
    return [
        (study, case)
        for study, sdef in cfg.get("studies", {}).items()
        for case in sdef.get("cases", {})
    ]


def mesh_study_cases(cfg: Mapping) -> dict[str, float]:
    """Case labels of the mesh-size study (Sec. 4.6): ``h_0_65_m`` -> 0.65."""
    return {
        "h_" + f"{float(s):.2f}".replace(".", "_") + "_m": float(s)
        for s in cfg["mesh_study"]["spacings_m"]
    }


# ----------------------------------------------------------------------------- resolution


def _table(cfg: Mapping, keys: tuple[str, ...]) -> Mapping:
    node: Any = cfg
    for k in keys:
        node = node.get(k, {}) if isinstance(node, Mapping) else {}
    return node if isinstance(node, Mapping) else {}


def _lookup(cfg: Mapping, key: str, name: Any, where: str) -> Any:
    keys, label = _SELECTIONS[key]
    table = _table(cfg, keys)
    if name not in table:
        known = ", ".join(sorted(map(str, table))) or "(none)"
        raise ConfigError(f"{where}.{key} = {name!r}: no such entry in {label}; known: {known}")
    return copy.deepcopy(table[name])


def _check_train(cfg: Mapping, name: Any, where: str) -> None:
    if name not in KNOWN_TRAINS:
        raise ConfigError(
            f"{where}.train = {name!r}: unknown train; known trains: {', '.join(KNOWN_TRAINS)}"
        )
    trains = cfg.get("trains") or {}
    if trains and name not in trains:
        raise ConfigError(
            f"{where}.train = {name!r}: not in the train database `trains` "
            f"(has: {', '.join(sorted(trains))})"
        )


def resolve_case(cfg: Mapping, settings: Mapping, where: str = "reference") -> dict:
    """Resolve case settings (``reference`` or a merged case) into physical tables.

    Returns ``{train, speed_km_h, speed_m_s, unevenness, soil, track, trench}`` where
    ``soil`` has its layers after ``soil_scale`` / ``soil_set``, ``track`` is the
    selected layout with the chosen rail profile, rail pad, sleeper spacing and
    substructure moduli applied and ``embankment``, ``under_sleeper_pad``,
    ``under_ballast_mat`` entries (dict or None), and ``trench`` is a dict or None.
    ``where`` prefixes error messages (e.g. ``studies.density.cases.rho_1800``).
    """
    known = set(cfg.get("reference", {})) | set(_SELECTIONS) | {
        "train", "speed_km_h", "unevenness_class", "soil_scale", "soil_set", "sleeper_spacing_m",
    }
    unknown = [k for k in settings if k not in known]
    if unknown:
        raise ConfigError(
            f"{where}: unknown override key(s) {', '.join(map(repr, unknown))}; "
            f"allowed: {', '.join(cfg.get('reference', {}))}"
        )

    _check_train(cfg, settings.get("train"), where)

    cls = settings.get("unevenness_class")
    classes = _table(cfg, ("unevenness", "classes"))
    if f"class_{cls}" not in classes:
        raise ConfigError(
            f"{where}.unevenness_class = {cls!r}: no unevenness.classes.class_{cls}; "
            f"known: {', '.join(sorted(classes))}"
        )
    unevenness = {k: copy.deepcopy(v) for k, v in cfg["unevenness"].items() if k != "classes"}
    unevenness["track_class"] = cls
    unevenness.update(copy.deepcopy(classes[f"class_{cls}"]))

    # soil
    soil_name = settings.get("soil")
    soil = _lookup(cfg, "soil", soil_name, where)
    soil["name"] = soil_name
    scale = settings.get("soil_scale") or {}
    values = settings.get("soil_set") or {}
    for key in scale:
        if key not in _SCALABLE_LAYER_KEYS:
            raise ConfigError(
                f"{where}.soil_scale.{key}: not a scalable layer property; "
                f"allowed: {', '.join(_SCALABLE_LAYER_KEYS)}"
            )
    for key in values:
        if key not in _SETTABLE_LAYER_KEYS:
            raise ConfigError(
                f"{where}.soil_set.{key}: not a layer property; "
                f"allowed: {', '.join(_SETTABLE_LAYER_KEYS)}"
            )
    for layer in soil["layers"]:
        for key, factor in scale.items():
            layer[key] = layer[key] * factor
        for key, value in values.items():
            layer[key] = value
    soil["modifiers"] = {"soil_scale": copy.deepcopy(dict(scale)), "soil_set": copy.deepcopy(dict(values))}

    # track
    track_name = settings.get("track")
    track = _lookup(cfg, "track", track_name, where)
    track["name"] = track_name
    variants = {}
    name = settings.get("rail_profile")
    if name is not None:
        track["rail"].update(_lookup(cfg, "rail_profile", name, where))
        track["rail"]["profile"] = name
    variants["rail_profile"] = track["rail"]["profile"]
    name = settings.get("rail_pad")
    if name is not None:
        track["rail_pad"] = _lookup(cfg, "rail_pad", name, where)
    variants["rail_pad"] = name
    spacing = settings.get("sleeper_spacing_m")
    if spacing is not None:
        track["sleeper"]["spacing_m"] = spacing
    name = settings.get("substructure")
    if name is not None:
        track = deep_merge(track, _lookup(cfg, "substructure", name, where))
    variants["substructure"] = name
    for key in ("embankment", "under_sleeper_pad", "under_ballast_mat"):
        name = settings.get(key)
        track[key] = None if name is None else _lookup(cfg, key, name, where)
        if name is not None:
            track[key]["name"] = name
        variants[key] = name
    track["variants"] = variants

    name = settings.get("trench")
    trench = None
    if name is not None:
        trench = _lookup(cfg, "trench", name, where)
        trench["name"] = name

    speed = settings.get("speed_km_h")
    return {
        "train": settings.get("train"),
        "speed_km_h": speed,
        "speed_m_s": speed / 3.6 if isinstance(speed, (int, float)) else None,
        "unevenness": unevenness,
        "soil": soil,
        "track": track,
        "trench": trench,
    }


def case_config(cfg: Mapping, study: str, case: str) -> dict:
    """Config of one study case.

    Returns a deep copy of ``cfg`` in which ``reference`` is the reference settings
    deep-merged with the case's overrides, and ``case`` holds
    ``{study, case, section, figures, overrides, settings}`` plus the resolved
    physical tables of :func:`resolve_case` (``train``, ``speed_km_h``,
    ``speed_m_s``, ``unevenness``, ``soil``, ``track``, ``trench``).
    """
    studies = cfg.get("studies", {})
    if study not in studies:
        raise ConfigError(
            f"studies.{study}: unknown study; known: {', '.join(studies) or '(none)'}"
        )
    sdef = studies[study]
    cases = sdef.get("cases", {})
    if case not in cases:
        extra = ""
        if sdef.get("cases_from"):
            extra = f" (this study's cases come from {sdef['cases_from']}; see mesh_study_cases())"
        raise ConfigError(
            f"studies.{study}.cases.{case}: unknown case; known: "
            f"{', '.join(cases) or '(none)'}{extra}"
        )
    overrides = cases[case] or {}
    settings = deep_merge(cfg["reference"], overrides)
    resolved = resolve_case(cfg, settings, where=f"studies.{study}.cases.{case}")
    out = copy.deepcopy(dict(cfg))
    out["reference"] = settings
    out["case"] = {
        "study": study,
        "case": case,
        "section": sdef.get("section"),
        "figures": list(sdef.get("figures", [])),
        "overrides": copy.deepcopy(overrides),
        "settings": copy.deepcopy(settings),
        **resolved,
    }
    return out


def response_health(cfg: Mapping) -> dict:
    """The ``response_health`` section as floats: the limits of the response stage's
    health gates (``railvib.response.check_health``)."""
    return {k: float(v) for k, v in cfg["response_health"].items()}


MIN_NZ_CELLS_SBP4 = 8


@functools.lru_cache(maxsize=1)
def _train_db() -> dict:
    text = (Path(__file__).parent / "data" / "trains.yaml").read_text(encoding="utf-8")
    return yaml.safe_load(text).get("trains", {})


def train_axle_positions(name: str) -> list[float]:
    """Axle positions (m behind the first axle) of a train of railvib/data/trains.yaml, read
    without numpy (railvib.vehicle.train builds the same positions)."""
    out = []
    for bogie in _train_db()[name]["bogies"]:
        n = len(bogie.get("axle_types", [bogie["type"]] * 2))
        c, wb = float(bogie["centre_m"]), float(bogie["wheelbase_m"])
        out += [c - wb / 2 + wb * k / (n - 1) for k in range(n)] if n > 1 else [c]
    return out


def passage(cfg: Mapping, resolved: Mapping) -> dict:
    """When the first and the last axle of a case's train pass the receivers' section.

    Returns ``{n_axles, section_y_m, first_s, last_s, n_past}``: the first axle starts
    :data:`RUN_IN_M` before the model, the receivers' section is at
    ``y_fraction * size_y_m``; ``n_past`` axles have passed it by ``time.duration_s``
    (the indicators cover their part of the passage).
    """
    pos = train_axle_positions(resolved["train"])
    v = float(resolved["speed_m_s"])
    y_r = float(cfg["receivers"]["y_fraction"]) * float(cfg["ground_mesh"]["size_y_m"])
    dur = float(cfg["time"]["duration_s"])
    times = [(RUN_IN_M + y_r + x) / v for x in pos]
    return dict(n_axles=len(pos), section_y_m=y_r, first_s=times[0], last_s=times[-1],
                n_past=sum(t <= dur for t in times))


def main(argv=None) -> int:
    """``python -m railvib.config FILE [FILE ...]``: check config files as the workflow does
    (YAML errors and duplicate keys with file and line, then the merged config's
    validation), for the errors Snakemake reports without a line (it reads --configfile
    files before the workflow runs)."""
    import sys

    paths = list(sys.argv[1:] if argv is None else argv)
    if not paths:
        print("usage: python -m railvib.config config/config.yaml [overlay.yaml ...]", file=sys.stderr)
        return 2
    try:
        check_config_files(paths)
        merged: dict = {}
        for path in paths:
            merged = deep_merge(merged, load_yaml(Path(path)))
        validate_config(merged)
    except ConfigError as exc:
        print(f"invalid configuration: {exc}", file=sys.stderr)
        return 1
    print(f"configuration OK: {', '.join(paths)}")
    return 0


def validate_config(cfg: Mapping, schema_path: str | Path | None = None) -> Mapping:
    """Validate ``cfg`` against the JSON Schema, then run the cross-field checks
    (:func:`railvib.configcheck.validate_config`; imported here, at the call, because
    the checks build on this module's case resolution).

    Returns ``cfg`` (unchanged) or raises :class:`ConfigError` listing every problem
    with its key path, the offending value and what is allowed.
    """
    from railvib import configcheck

    return configcheck.validate_config(cfg, schema_path)


if __name__ == "__main__":
    raise SystemExit(main())
