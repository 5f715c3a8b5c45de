"""Validation of a configuration: the JSON Schema, then the cross-field checks.

:func:`validate_config` (also :func:`railvib.config.validate_config`) checks a
configuration against ``workflow/schemas/config.schema.yaml`` and then runs the checks
JSON Schema cannot express, listed in :mod:`railvib.config`'s docstring (mesh
resolution, cut-off order, study overrides, geometry, run memory, ...). Every problem is
reported at once, each with its key path, the offending value and what is allowed, in
one :class:`railvib.config.ConfigError`.

Imported while Snakemake parses the workflow: the standard library, PyYAML and
jsonschema only.
"""

from __future__ import annotations

import functools
import math
import re
from pathlib import Path
from typing import Any, Iterator, Mapping

import jsonschema

from railvib.config import (DEFAULT_MAX_RESPONSE_MEMORY_MB, DEFAULT_MIN_POINTS_PER_WAVELENGTH, DEFAULT_SCHEMA_PATH,
                            KNOWN_TRAINS, MIN_CELL_ASPECT, MIN_CELLS_FROM_FIXED_END, MIN_NZ_CELLS, MIN_NZ_CELLS_SBP4,
                            MIN_STEPS_PER_PERIOD, RUN_IN_M, ConfigError, deep_merge, grid_spacing,
                            load_yaml, passage, resolve_case, study_cases)
from railvib.material import Material
from railvib.studies import STUDY_NAMES

__all__ = ["validate_config", "fmt_path"]


def _shear_wave_speed(entry: Mapping, where: str) -> float:
    """V_S in m/s of the material of a config entry (:class:`railvib.material.Material`);
    :class:`ConfigError` naming ``where`` for a material out of range."""
    try:
        return Material.from_mapping(entry).shear_wave_speed_m_s
    except ValueError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def fmt_path(parts) -> str:
    """A key path (keys and list indices) as it reads in a message: ``a.b[2].c``."""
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


@functools.lru_cache(maxsize=8)
def _schema_validator(schema_path: str):
    path = Path(schema_path)
    schema = load_yaml(path)
    if not isinstance(schema, dict):
        raise ConfigError(f"{path}: a JSON Schema must be a mapping")
    cls = jsonschema.validators.validator_for(schema, default=jsonschema.Draft202012Validator)
    try:
        cls.check_schema(schema)
    except jsonschema.exceptions.SchemaError as exc:
        raise ConfigError(f"{path}: invalid JSON Schema: {exc.message}") from exc
    return cls(schema)


def _format_schema_error(err: jsonschema.exceptions.ValidationError) -> str:
    path = fmt_path(err.absolute_path)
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
        key=lambda e: (fmt_path(e.absolute_path), str(e.validator)),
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


def _check_response_health(cfg: Mapping, problems: list[str]) -> None:
    rh = cfg["response_health"]
    if rh["max_contact_omega_h"] <= rh["substep_omega_h"]:
        problems.append(
            f"response_health.max_contact_omega_h = {rh['max_contact_omega_h']}: allowed > "
            f"response_health.substep_omega_h = {rh['substep_omega_h']} (the resolution the sub-steps "
            f"are chosen for; the largest contact force always needs a little more)"
        )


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
    ties = cfg["ground_mesh"].get("track_ground_ties", "lattice")
    if ties == "all" and (cfg["ground_mesh"].get("ground_constraint_points", "lattice") != "all" or scheme != "sbp4"):
        problems.append(
            f"ground_mesh.track_ground_ties = all needs ground_mesh.ground_constraint_points = all and "
            f"fd_scheme = sbp4 (got {cfg['ground_mesh'].get('ground_constraint_points', 'lattice')!r}, {scheme!r}): "
            "the residual ties need the full ground's static flexibility (rule ground_statics); allowed: lattice"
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
        yield (f"{fmt_path(path)} = {node!r}: not a finite number; allowed: a finite number (YAML reads "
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
