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
"""

from __future__ import annotations

import copy
import functools
import math
import re
from pathlib import Path
from typing import Any, Iterator, Mapping

import jsonschema
import yaml

from railvib.material import Material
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


def _load_yaml(path: Path) -> Any:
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
        data = _load_yaml(path)
        if not isinstance(data, dict):
            raise ConfigError(f"{path}: a config file must be a mapping of keys at the top level; got "
                              f"{'an empty file' if data is None else type(data).__name__}")
        if key is not None:
            _CHECKED_FILES.add(key)


def load_config(path: str | Path, *, validate: bool = True) -> dict:
    """Read a YAML configuration file; validate it unless ``validate=False``."""
    path = Path(path)
    cfg = _load_yaml(path)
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


def _shear_wave_speed(entry: Mapping, where: str) -> float:
    """V_S in m/s of the material of a config entry (:class:`railvib.material.Material`);
    :class:`ConfigError` naming ``where`` for a material out of range."""
    try:
        return Material.from_mapping(entry).shear_wave_speed_m_s
    except ValueError as exc:
        raise ConfigError(f"{where}: {exc}") from None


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


def _fmt_path(parts) -> str:
    out = ""
    for part in parts:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out or "<config>"


def _short_repr(value: Any, limit: int = 160) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


_NUMERIC_RE = re.compile(r"^\s*([+-]?)(\d+)(?:\.(\d*))?(?:[eE]([+-]?)(\d+))?\s*$")


def _number_hint(value: Any) -> str:
    """A fix-it hint when a number was written so that YAML read a string."""
    if not isinstance(value, str):
        return ""
    m = _NUMERIC_RE.match(value)
    if not m:
        return ""
    sign, ipart, frac, esign, exp = m.groups()
    if exp is not None:
        fixed = f"{sign}{ipart}.{frac or '0'}e{esign or '+'}{exp}"
        return (
            f"; hint: YAML 1.1 reads {value.strip()} as a STRING (a float needs a '.' "
            f"and a signed exponent): write {fixed}"
        )
    return f"; hint: {value!r} is a quoted string: write it without quotes"


# ----------------------------------------------------------------------------- schema


@functools.lru_cache(maxsize=8)
def _schema_validator(schema_path: str):
    path = Path(schema_path)
    schema = _load_yaml(path)
    if not isinstance(schema, dict):
        raise ConfigError(f"{path}: a JSON Schema must be a mapping")
    cls = jsonschema.validators.validator_for(schema, default=jsonschema.Draft202012Validator)
    try:
        cls.check_schema(schema)
    except jsonschema.exceptions.SchemaError as exc:
        raise ConfigError(f"{path}: invalid JSON Schema: {exc.message}") from exc
    return cls(schema)


def _format_schema_error(err: jsonschema.exceptions.ValidationError) -> str:
    path = _fmt_path(err.absolute_path)
    inst = err.instance
    desc = err.schema.get("description") if isinstance(err.schema, Mapping) else None
    if "propertyNames" in err.absolute_schema_path:
        return f"{path}: key {inst!r} is not allowed: {err.message}" + (
            f" (allowed: {desc})" if desc else ""
        )
    if err.validator == "additionalProperties" and isinstance(inst, Mapping):
        allowed = list(err.schema.get("properties", {}))
        patterns = list(err.schema.get("patternProperties", {}))
        extra = [
            k for k in inst
            if k not in allowed and not any(re.search(p, str(k)) for p in patterns)
        ]
        shown = ", ".join(allowed + [f"/{p}/" for p in patterns])
        return (
            f"{path}: unknown key(s) {', '.join(repr(k) for k in extra)}; allowed keys: {shown}"
        )
    if err.validator == "required":
        return f"{path}: {err.message}"
    msg = f"{path} = {_short_repr(inst)}: {err.message}"
    if desc:
        msg += f" (allowed: {desc})"
    return msg + _number_hint(inst)


def _schema_check(cfg: Mapping, schema_path: Path) -> list[str]:
    validator = _schema_validator(str(Path(schema_path).resolve()))
    errors = sorted(
        validator.iter_errors(cfg),
        key=lambda e: (_fmt_path(e.absolute_path), str(e.validator)),
    )
    return [_format_schema_error(e) for e in errors]


def _raise(problems: list[str]) -> None:
    if not problems:
        return
    if len(problems) == 1:
        raise ConfigError(problems[0])
    shown = problems[:20]
    more = f"\n  ... and {len(problems) - len(shown)} more" if len(problems) > len(shown) else ""
    raise ConfigError(
        f"{len(problems)} configuration problems:\n  - " + "\n  - ".join(shown) + more
    )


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


# ----------------------------------------------------------------------------- cross checks


def _iter_resolved(cfg: Mapping, problems: list[str]) -> Iterator[tuple[str, dict]]:
    """Resolve the reference and every explicit study case; collect resolution errors."""
    try:
        yield "reference", resolve_case(cfg, cfg["reference"], "reference")
    except ConfigError as exc:
        problems.append(str(exc))
    for study, case in study_cases(cfg):
        where = f"studies.{study}.cases.{case}"
        settings = deep_merge(cfg["reference"], cfg["studies"][study]["cases"][case] or {})
        try:
            yield where, resolve_case(cfg, settings, where)
        except ConfigError as exc:
            problems.append(str(exc))


def _check_ground_resolution(cfg: Mapping, soils: list[tuple[str, dict]], problems: list[str]) -> None:
    gm = cfg["ground_mesh"]
    ppw = gm.get("min_points_per_wavelength", DEFAULT_MIN_POINTS_PER_WAVELENGTH)
    spacing = gm["spacing_m"]
    hx = grid_spacing(gm["size_x_m"], spacing)
    hy = grid_spacing(gm["size_y_m"], spacing)
    h_plane = max(hx, hy)
    nz = gm["nz_cells_per_layer"]
    failures = []  # (points, culprit, message, where)
    for where, soil in soils:
        for i, layer in enumerate(soil["layers"]):
            fkey = "layer_1" if i == 0 else "other_layers"
            f = gm["f_max_hz"][fkey]
            vs = _shear_wave_speed(layer, f"{where}.layers[{i}]")
            hz = layer["thickness_m"] / nz
            h = max(h_plane, hz)
            points = vs / (h * f)
            if points >= ppw:
                continue
            if h_plane >= hz:
                culprit = "ground_mesh.spacing_m"
                what = f"ground_mesh.spacing_m = {spacing} (grid {hx:.4g} x {hy:.4g} m)"
            else:
                culprit = "ground_mesh.nz_cells_per_layer"
                what = (
                    f"ground_mesh.nz_cells_per_layer = {nz} (vertical spacing "
                    f"{layer['thickness_m']} m / {nz} = {hz:.4g} m)"
                )
            failures.append((
                points,
                culprit,
                f"{what} is too coarse for {where}.layers[{i}] (V_S = {vs:.1f} m/s) at "
                f"ground_mesh.f_max_hz.{fkey} = {f} Hz: {points:.2f} points per shear "
                f"wavelength < ground_mesh.min_points_per_wavelength = {ppw}; allowed: "
                f"h <= V_S / (ppw f_max) = {vs / (ppw * f):.3f} m (or a cut-off "
                f"<= {vs / (ppw * h):.1f} Hz)",
                f"{where}.layers[{i}]",
            ))
    # one message per culprit: the worst layer in full, the others listed
    for culprit in sorted({c for _, c, _, _ in failures}):
        mine = sorted((x for x in failures if x[1] == culprit), key=lambda x: x[0])
        msg = mine[0][2]
        if len(mine) > 1:
            others = [x[3] for x in mine[1:]]
            listed = ", ".join(others[:6]) + (", ..." if len(others) > 6 else "")
            msg += f"; also too coarse for {len(others)} more layer(s): {listed}"
        problems.append(msg)


def _check_mesh_study(cfg: Mapping, problems: list[str]) -> None:
    ms = cfg["mesh_study"]
    ppw = cfg["ground_mesh"].get("min_points_per_wavelength", DEFAULT_MIN_POINTS_PER_WAVELENGTH)
    nz = ms["nz_cells"]
    if nz < MIN_NZ_CELLS:
        problems.append(
            f"mesh_study.nz_cells = {nz}: allowed >= {MIN_NZ_CELLS} (the boundary stencils "
            f"of Eqs. 199-202 need 5 points)"
        )
        return
    lx, ly, lz = ms["size_m"]
    finest = min(ms["spacings_m"])
    h = max(grid_spacing(lx, finest), grid_spacing(ly, finest), lz / nz)
    vs = _shear_wave_speed(ms, "mesh_study")
    f = ms["f_max_hz"]
    if vs / (h * f) < ppw:
        problems.append(
            f"mesh_study.spacings_m: the finest spacing {finest} m (grid {h:.4g} m) gives "
            f"{vs / (h * f):.2f} points per shear wavelength (V_S = {vs:.1f} m/s) at "
            f"mesh_study.f_max_hz = {f} Hz; allowed: the finest mesh must resolve f_max, "
            f"h <= V_S / (ppw f_max) = {vs / (ppw * f):.3f} m with ppw = {ppw}"
        )


def _check_track_resolution(cfg: Mapping, tracks: list[tuple[str, dict]], problems: list[str]) -> None:
    tm = cfg["track_mesh"]
    ppw = cfg["ground_mesh"].get("min_points_per_wavelength", DEFAULT_MIN_POINTS_PER_WAVELENGTH)
    h, f = tm["element_size_m"], tm["f_max_hz"]
    h_emb = tm.get("embankment_element_size_m", h)
    seen = set()
    for where, track in tracks:
        parts = [("ballast", track["ballast"]), ("subballast", track["subballast"]),
                 ("subgrade", track["subgrade"])]
        if track.get("embankment"):
            parts.append(("embankment", track["embankment"]))
        for part, mat in parts:
            key = (part, mat["youngs_modulus_pa"], mat["poisson_ratio"], mat["density_kg_m3"])
            if key in seen:
                continue
            seen.add(key)
            hp, hkey = (h_emb, "embankment_element_size_m") if part == "embankment" else (h, "element_size_m")
            vs = _shear_wave_speed(mat, f"{where}.{part}")
            if vs / (hp * f) < ppw:
                problems.append(
                    f"track_mesh.{hkey} = {hp} is too coarse for the {part} of {where} "
                    f"(V_S = {vs:.1f} m/s) at track_mesh.f_max_hz = {f} Hz: "
                    f"{vs / (hp * f):.2f} points per shear wavelength < {ppw}; allowed: "
                    f"element size <= {vs / (ppw * f):.3f} m"
                )
    if h_emb < h:
        problems.append(
            f"track_mesh.embankment_element_size_m = {h_emb}: allowed >= track_mesh.element_size_m = {h} "
            f"(the embankment's nodes are a subset of the track's along y)"
        )


def _check_frequencies(cfg: Mapping, problems: list[str]) -> None:
    for section, fm in (("ground_mesh.f_max_hz", cfg["ground_mesh"]["f_max_hz"]),
                        ("frequency_limits_hz", cfg["frequency_limits_hz"])):
        layer_min = min(fm["layer_1"], fm["other_layers"])
        if fm["ground_coupling"] > layer_min:
            problems.append(
                f"{section}.ground_coupling = {fm['ground_coupling']}: allowed <= the layer "
                f"cut-offs (min(layer_1, other_layers) = {layer_min}): coupled modes need "
                f"the layers' modes above them (Sec. 5.7)"
            )
        if fm["ground_fixing"] > fm["ground_coupling"]:
            problems.append(
                f"{section}.ground_fixing = {fm['ground_fixing']}: allowed <= "
                f"{section}.ground_coupling = {fm['ground_coupling']} (Sec. 5.7)"
            )
        if fm["track_ground_coupling"] > fm["ground_fixing"]:
            problems.append(
                f"{section}.track_ground_coupling = {fm['track_ground_coupling']}: allowed <= "
                f"{section}.ground_fixing = {fm['ground_fixing']}"
            )
    f_tg = cfg["ground_mesh"]["f_max_hz"]["track_ground_coupling"]
    if cfg["track_mesh"]["f_max_hz"] < f_tg:
        problems.append(
            f"track_mesh.f_max_hz = {cfg['track_mesh']['f_max_hz']}: allowed >= "
            f"ground_mesh.f_max_hz.track_ground_coupling = {f_tg}"
        )
    if cfg["frequency_limits_hz"]["track"] < cfg["frequency_limits_hz"]["track_ground_coupling"]:
        problems.append(
            f"frequency_limits_hz.track = {cfg['frequency_limits_hz']['track']}: allowed >= "
            f"frequency_limits_hz.track_ground_coupling"
        )
    dt = cfg["time"]["step_s"]
    if dt * f_tg > 1.0 / MIN_STEPS_PER_PERIOD:
        problems.append(
            f"time.step_s = {dt}: too large for ground_mesh.f_max_hz.track_ground_coupling = "
            f"{f_tg} Hz; allowed: <= 1/({MIN_STEPS_PER_PERIOD:g} f) = "
            f"{1.0 / (MIN_STEPS_PER_PERIOD * f_tg):.3g} s"
        )


def response_health(cfg: Mapping) -> dict:
    """The ``response_health`` section as floats: the limits of the response stage's
    health gates (``railvib.response.check_health``)."""
    return {k: float(v) for k, v in cfg["response_health"].items()}


def _check_response_health(cfg: Mapping, problems: list[str]) -> None:
    rh = cfg["response_health"]
    if rh["max_contact_omega_h"] <= rh["substep_omega_h"]:
        problems.append(
            f"response_health.max_contact_omega_h = {rh['max_contact_omega_h']}: allowed > "
            f"response_health.substep_omega_h = {rh['substep_omega_h']} (the resolution the sub-steps "
            f"are chosen for; the largest contact force always needs a little more)"
        )


MIN_NZ_CELLS_SBP4 = 8


def _check_nz(cfg: Mapping, problems: list[str]) -> None:
    nz = cfg["ground_mesh"]["nz_cells_per_layer"]
    scheme = cfg["ground_mesh"].get("fd_scheme", "w-afda")
    if scheme == "sbp4" and nz < MIN_NZ_CELLS_SBP4:
        problems.append(
            f"ground_mesh.nz_cells_per_layer = {nz}: allowed >= {MIN_NZ_CELLS_SBP4} with "
            f"ground_mesh.fd_scheme = sbp4 (its two boundary closures span 4 points each)"
        )
    if nz < MIN_NZ_CELLS:
        problems.append(
            f"ground_mesh.nz_cells_per_layer = {nz}: allowed >= {MIN_NZ_CELLS} (the boundary "
            f"stencils of Eqs. 199-202 need 5 points)"
        )
    if cfg["ground_mesh"].get("ground_constraint_points", "lattice") == "all" and scheme != "sbp4":
        problems.append(
            "ground_mesh.ground_constraint_points = all needs ground_mesh.fd_scheme = sbp4: the W-AFDA "
            "layers carry the tangential face displacements only as extrapolated values"
        )


def _check_geometry(cfg: Mapping, resolved: list[tuple[str, dict]], problems: list[str]) -> None:
    size_x = cfg["ground_mesh"]["size_x_m"]
    distances = cfg["receivers"]["distances_m"]
    for i, d in enumerate(distances):
        if d >= size_x:
            problems.append(
                f"receivers.distances_m[{i}] = {d}: outside the ground block; allowed: "
                f"< ground_mesh.size_x_m = {size_x}"
            )
    for study, sdef in cfg["studies"].items():
        for i, d in enumerate(sdef.get("detail_receivers_m", [])):
            if d not in distances:
                problems.append(
                    f"studies.{study}.detail_receivers_m[{i}] = {d}: not a receiver; allowed: "
                    f"one of receivers.distances_m {distances}"
                )
    u = cfg["unevenness"]
    if u["wavelength_min_m"] >= u["wavelength_max_m"]:
        problems.append(
            f"unevenness.wavelength_min_m = {u['wavelength_min_m']}: allowed < "
            f"unevenness.wavelength_max_m = {u['wavelength_max_m']}"
        )
    for name, t in cfg["trenches"].items():
        inner = t["centre_distance_m"] - 0.5 * t["width_m"]
        outer_edge = t["centre_distance_m"] + 0.5 * t["width_m"]
        if inner <= 0.0 or outer_edge >= size_x:
            problems.append(
                f"trenches.{name}: spans x = {inner} ... {outer_edge} m; allowed: inside the "
                f"ground block 0 < x < ground_mesh.size_x_m = {size_x}"
            )
        blocks = t.get("thesis_block_widths_m")
        if blocks and abs(blocks[0] - inner) > 1e-9:
            problems.append(
                f"trenches.{name}.thesis_block_widths_m[0] = {blocks[0]}: allowed: "
                f"centre_distance_m - width_m / 2 = {inner}"
            )
    for name, e in cfg["tracks"]["embankments"].items():
        run = 0.5 * (e["bottom_width_m"] - e["top_width_m"])
        expected = e["height_m"] / math.tan(math.radians(e["slope_deg"]))
        if abs(run - expected) > 0.01 * max(expected, 1e-12):
            problems.append(
                f"tracks.embankments.{name}.slope_deg = {e['slope_deg']}: inconsistent with "
                f"height_m / tan(slope) = {expected:.4g} m vs (bottom_width_m - top_width_m)/2 "
                f"= {run:.4g} m; allowed: agreement within 1 %"
            )
    seen = set()
    for where, res in resolved:
        track, soil, trench = res["track"], res["soil"], res["trench"]
        sl = track["sleeper"]
        if sl["length_m"] >= sl["spacing_m"]:
            problems.append(
                f"{where}: sleeper length_m = {sl['length_m']} (along the track) >= "
                f"spacing_m = {sl['spacing_m']}; allowed: sleepers shorter than their spacing"
            )
        emb = track.get("embankment")
        if emb and emb["top_width_m"] < track["subgrade"]["bottom_width_m"]:
            problems.append(
                f"{where}: embankment {emb['name']!r} top_width_m = {emb['top_width_m']} is "
                f"narrower than the subgrade bottom ({track['subgrade']['bottom_width_m']} m)"
            )
        if trench is not None:
            key = (trench["name"], soil["name"], soil["layers"][0]["thickness_m"])
            if key in seen:
                continue
            seen.add(key)
            top = soil["layers"][0]["thickness_m"]
            if abs(trench["depth_m"] - top) > 1e-9:
                problems.append(
                    f"trenches.{trench['name']}.depth_m = {trench['depth_m']} used by {where}: "
                    f"allowed: the thickness of the first soil layer (soils.{soil['name']}."
                    f"layers[0].thickness_m = {top}); Sec. 8.3 splits that layer into two blocks"
                )


def _check_studies(cfg: Mapping, resolved: dict[str, dict], problems: list[str]) -> None:
    ref = resolved.get("reference")
    for study, sdef in cfg["studies"].items():
        if study not in STUDY_NAMES:
            problems.append(
                f"studies: key {study!r} is not a known study; allowed: {', '.join(STUDY_NAMES)}"
            )
        cases = sdef.get("cases", {})
        if sdef.get("cases_from"):
            if cases:
                problems.append(
                    f"studies.{study}.cases: must be empty when cases_from = "
                    f"{sdef['cases_from']!r} (the cases come from that section)"
                )
            continue
        if not cases:
            problems.append(f"studies.{study}.cases: empty; allowed: at least one case")
        rc = sdef.get("reference_case")
        if rc is None:
            continue
        if rc not in cases:
            problems.append(
                f"studies.{study}.reference_case = {rc!r}: not one of its cases "
                f"({', '.join(cases)})"
            )
            continue
        mine = resolved.get(f"studies.{study}.cases.{rc}")
        if ref is not None and mine is not None and mine != ref:
            diff = sorted(k for k in ref if ref[k] != mine.get(k))
            problems.append(
                f"studies.{study}.reference_case = {rc!r}: that case differs from the "
                f"reference in {', '.join(diff)}; allowed: a case equal to `reference`"
            )


def _non_finite(node: Any, path: tuple = ()) -> Iterator[str]:
    """Key paths of the non-finite numbers (inf, nan) under ``node``."""
    if isinstance(node, float) and not math.isfinite(node):
        yield (f"{_fmt_path(path)} = {node!r}: not a finite number; allowed: a finite number (YAML reads "
               f"1.0e+400 as inf and .nan / .inf as nan / inf)")
    elif isinstance(node, Mapping):
        for k, v in node.items():
            yield from _non_finite(v, path + (k,))
    elif isinstance(node, (list, tuple)):
        for i, v in enumerate(node):
            yield from _non_finite(v, path + (i,))


@functools.lru_cache(maxsize=32)
def _def_validator(schema_path: str, name: str):
    """A validator of one ``$defs`` entry of the schema (for the resolved cases)."""
    full = _schema_validator(schema_path)
    sub = {"$ref": f"#/$defs/{name}", "$defs": full.schema["$defs"]}
    return type(full)(sub)


def _check_resolved_cases(cfg: Mapping, resolved: list[tuple[str, dict]], schema_path: Path,
                          problems: list[str]) -> None:
    """Every case after its overrides, soil_scale / soil_set and table selections passes the
    same schema checks (ranges, types) and finiteness as the base config's tables."""
    seen = set()
    key = str(Path(schema_path).resolve())
    for where, res in resolved:
        if where == "reference":
            continue
        soil = {k: v for k, v in res["soil"].items() if k not in ("name", "modifiers")}
        track = {k: v for k, v in res["track"].items()
                 if k not in ("name", "variants", "embankment", "under_sleeper_pad", "under_ballast_mat")}
        mods = res["soil"]["modifiers"]
        for what, name, obj in ((f"soils.{res['soil']['name']} after its soil_scale/soil_set", "soil", soil),
                                (f"tracks.layouts.{res['track']['name']} with its selections", "track_layout",
                                 track)):
            if name == "soil" and not (mods["soil_scale"] or mods["soil_set"]):
                continue
            tag = (name, repr(obj))
            if tag in seen:
                continue
            seen.add(tag)
            found = list(_non_finite(obj))
            found += sorted(_format_schema_error(e) for e in _def_validator(key, name).iter_errors(obj))
            problems += [f"{where} ({what}): {msg}" for msg in found]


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


def _track_half_width(track: Mapping) -> float:
    """Half the width of the track's bottom (its subgrade; an embankment's slopes may carry
    receivers, as in Sec. 7.3.6)."""
    return float(track["subgrade"]["bottom_width_m"]) / 2


def _check_runs(cfg: Mapping, resolved: list[tuple[str, dict]], problems: list[str]) -> None:
    """Runs that cannot give meaningful numbers, refused before any work: the passage does
    not reach the receivers' section; more time steps than the response's memory limit
    allows; receivers under the track or beside a fixed end; layers too thin for their
    cells."""
    gm, t, rec = cfg["ground_mesh"], cfg["time"], cfg["receivers"]
    dur, dt = float(t["duration_s"]), float(t["step_s"])
    limit = float(t.get("max_response_memory_mb", DEFAULT_MAX_RESPONSE_MEMORY_MB))
    n_t = dur / dt + 1
    n_rec = len(rec["distances_m"])
    h = max(grid_spacing(gm["size_x_m"], gm["spacing_m"]), grid_spacing(gm["size_y_m"], gm["spacing_m"]))
    y_r = float(rec["y_fraction"]) * float(gm["size_y_m"])
    margin = MIN_CELLS_FROM_FIXED_END * h
    if not margin <= y_r <= float(gm["size_y_m"]) - margin:
        problems.append(
            f"receivers.y_fraction = {rec['y_fraction']}: the receivers' section y = {y_r:.4g} m is within "
            f"{MIN_CELLS_FROM_FIXED_END} cells ({margin:.3g} m) of a fixed end of the model (y = 0 or "
            f"{gm['size_y_m']} m), where the ground is held; allowed: {margin / gm['size_y_m']:.3g} <= y_fraction "
            f"<= {1 - margin / gm['size_y_m']:.3g}")
    nz = gm["nz_cells_per_layer"]
    seen_soil, seen_run, seen_track = set(), set(), set()
    for where, res in resolved:
        for i, layer in enumerate(res["soil"]["layers"]):
            hz = float(layer["thickness_m"]) / nz
            key = (res["soil"]["name"], i, hz)
            if key in seen_soil or hz >= MIN_CELL_ASPECT * h:
                continue
            seen_soil.add(key)
            problems.append(
                f"{where}: soils.{res['soil']['name']}.layers[{i}].thickness_m = {layer['thickness_m']} (after the "
                f"case's soil_scale/soil_set) gives {nz} cells of {hz:.3g} m, under {MIN_CELL_ASPECT:g} x the "
                f"in-plane spacing {h:.4g} m; allowed: thickness_m >= {MIN_CELL_ASPECT * h * nz:.4g} m "
                f"(ground_mesh.nz_cells_per_layer = {nz})")
        half = _track_half_width(res["track"])
        for i, d in enumerate(rec["distances_m"]):
            if d <= half and (half, i) not in seen_track:
                seen_track.add((half, i))
                problems.append(
                    f"receivers.distances_m[{i}] = {d}: under the track of {where} (tracks.layouts."
                    f"{res['track']['name']}: its subgrade reaches x = {half:.4g} m); allowed: > {half:.4g} m")
        if res.get("train") not in KNOWN_TRAINS or not res.get("speed_m_s"):
            continue
        key = (res["train"], res["speed_m_s"])
        if key in seen_run:
            continue
        seen_run.add(key)
        pas = passage(cfg, res)
        if pas["first_s"] > dur:
            problems.append(
                f"time.duration_s = {dur}: too short for {where} ({res['train']} at {res['speed_km_h']} km/h): the "
                f"first axle starts {RUN_IN_M:g} m before the model and reaches the receivers' section "
                f"(y = {pas['section_y_m']:.4g} m) only at {pas['first_s']:.3g} s; allowed: duration_s >= "
                f"{pas['first_s']:.3g} s (the indicators then cover the axles that have passed the section; "
                f"the whole train has passed it at {pas['last_s']:.3g} s)")
        mem_mb = 8.0 * n_t * (3 * n_rec + 6 * pas["n_axles"] + 1) * 2 / 1e6
        if mem_mb > limit and ("mem", pas["n_axles"]) not in seen_run:
            seen_run.add(("mem", pas["n_axles"]))
            problems.append(
                f"time.step_s = {dt}, time.duration_s = {dur}: {n_t:.4g} time steps; the response of {where} "
                f"({pas['n_axles']} axles, {n_rec} receivers) would need about {mem_mb:.4g} MB for its time "
                f"histories, over time.max_response_memory_mb = {limit:g}; allowed: duration_s / step_s <= "
                f"{limit * 1e6 / (16.0 * (3 * n_rec + 6 * pas['n_axles'] + 1)):.4g}")


def validate_config(cfg: Mapping, schema_path: str | Path | None = None) -> Mapping:
    """Validate ``cfg`` against the JSON Schema, then run the cross-field checks.

    Returns ``cfg`` (unchanged) or raises :class:`ConfigError` listing every problem
    with its key path, the offending value and what is allowed.
    """
    if not isinstance(cfg, Mapping):
        raise ConfigError(f"<config>: must be a mapping, got {type(cfg).__name__}")
    schema_path = Path(schema_path) if schema_path is not None else DEFAULT_SCHEMA_PATH
    _raise(list(_non_finite(cfg)))
    _raise(_schema_check(cfg, schema_path))

    problems: list[str] = []
    _check_nz(cfg, problems)
    _check_mesh_study(cfg, problems)
    _check_frequencies(cfg, problems)
    _check_response_health(cfg, problems)

    resolved_list = list(_iter_resolved(cfg, problems))
    resolved = dict(resolved_list)
    case_problems: list[str] = []
    _check_resolved_cases(cfg, resolved_list, schema_path, case_problems)
    _raise(problems + case_problems if case_problems else [])   # the checks below assume in-range cases

    soils: list[tuple[str, dict]] = [(f"soils.{n}", s) for n, s in cfg["soils"].items()]
    for where, res in resolved_list:
        mods = res["soil"]["modifiers"]
        if mods["soil_scale"] or mods["soil_set"]:
            soils.append((f"{where} (soils.{res['soil']['name']} after soil_scale/soil_set)", res["soil"]))
    if cfg["ground_mesh"]["nz_cells_per_layer"] >= MIN_NZ_CELLS:
        _check_ground_resolution(cfg, soils, problems)

    tracks = [(f"tracks.layouts.{n}", t) for n, t in cfg["tracks"]["layouts"].items()]
    tracks += [(where, res["track"]) for where, res in resolved_list]
    _check_track_resolution(cfg, tracks, problems)

    _check_geometry(cfg, resolved_list, problems)
    _check_runs(cfg, resolved_list, problems)
    _check_studies(cfg, resolved, problems)
    _raise(problems)
    return cfg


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
            merged = deep_merge(merged, _load_yaml(Path(path)))
        validate_config(merged)
    except ConfigError as exc:
        print(f"invalid configuration: {exc}", file=sys.stderr)
        return 1
    print(f"configuration OK: {', '.join(paths)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
