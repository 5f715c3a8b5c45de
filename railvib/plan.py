"""The stage plan: which stage files each study case needs, and their names.

A study case (``reference`` deep-merged with the case's overrides, its soil scalings
applied: :func:`railvib.config.case_config`) needs a ground, a track, their coupled
system and a train run. Each is a stage file named by a content key of exactly the
config values that change it (:func:`stage_key`, one scheme for every stage), so that
cases and studies that share a value share its files and an edit reruns only what it
changes:

* **layers** (``results/layers/<layer id>.h5``, :mod:`railvib.naming`): one free-free
  eigen-analysis per layer thickness and Poisson's ratio; every layer of that geometry
  is its exact material scaling (Sec. 3.11), so the analysis covers the band
  :func:`layer_band_hz` of the most demanding one;
* **grounds** (``results/ground/g<key>/``): keyed by the layers, the mesh, the cut-offs
  and the FD scheme; the Rayleigh beta enters the file names from ``damp_ground`` on,
  so a damping study shares everything up to the fixed ground. Grounds whose layers
  differ by one factor on every E and one on every rho form a family
  (:func:`family_signature`); its softest member is fixed from its layers, the others
  are that fixed ground scaled (rule ``scale_ground``);
* **tracks** (``results/track/t<key>/``): keyed by the config data of the FE model;
* **systems** (``results/system/s<key>/``): a ground file, a track file and the
  coupling settings;
* **runs** (``results/response/r<key>.h5``): a system, the train, its speed, the
  unevenness (its wavelength range clamped to the coupled model's band:
  :func:`clamped_unevenness`), the time step and duration, the contact and the run-in
  :data:`railvib.config.RUN_IN_M`.

:class:`Plan` builds these registries for one validated config; the workflow's
``common.smk`` makes one at parse time and its input functions look up in it.

A trench case (Sec. 8.3) has a ground of its own: layer 1 as two blocks either side of
the trench (:mod:`railvib.trenchplan`), each a layer eigen-analysis of its width; every
ground of a study with a trench case, the trench-free one too, is on the lateral grid
``ground_mesh.trench_spacing_x_m`` (:meth:`Plan.trench_problem` says why a config
cannot build one).

This module is imported while Snakemake parses the workflow: standard library,
:mod:`railvib.config` (yaml, jsonschema), :mod:`railvib.naming` and
:mod:`railvib.trenchplan` only, no numpy.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import PurePosixPath
from typing import Mapping

from railvib import config as rvconfig
from railvib import figlist as rvfiglist
from railvib import naming
from railvib import studies as rvstudies
from railvib import trenchplan

__all__ = [
    "Plan",
    "PlanError",
    "add_ground_families",
    "clamped_unevenness",
    "family_signature",
    "layer_band_hz",
    "mesh_study_layers",
    "receiver_points",
    "stage_key",
    "track_footprint_half_width",
    "train_run",
]


class PlanError(ValueError):
    """A study, case or stage the config does not define, or a case the chain cannot build."""


# ------------------------------------------------------------------ the rules themselves
def stage_key(prefix: str, content) -> str:
    """Content key of a stage: ``prefix`` + the first 10 hex digits of the SHA-256 of
    ``content`` as JSON with sorted keys (tuples as lists).

    Parameters
    ----------
    prefix : str
        One letter naming the stage family (``g`` ground, ``t`` track, ``s`` system,
        ``r`` run).
    content : JSON-serialisable object
        Exactly the config values that change the stage's result.

    Raises
    ------
    TypeError
        If ``content`` holds a value JSON cannot represent (its key would not be stable).
    """
    text = json.dumps(content, sort_keys=True)
    return prefix + hashlib.sha256(text.encode()).hexdigest()[:10]


def layer_band_hz(f_cut_hz: float, youngs_ratio: float, density_ratio: float) -> float:
    """Band (Hz) a base layer eigen-analysis must reach so that the layer scaled from it
    by ``youngs_ratio`` (E / E_base) and ``density_ratio`` (rho / rho_base) keeps every
    mode below ``f_cut_hz``: scaling multiplies each frequency by
    sqrt(youngs_ratio / density_ratio) (Sec. 3.11)."""
    return f_cut_hz / math.sqrt(youngs_ratio / density_ratio)


def clamped_unevenness(unevenness: Mapping, speed_m_s: float, f_band_hz: float) -> dict:
    """The case's unevenness with its shortest wavelength raised to speed / band.

    Unevenness shorter than ``speed_m_s / f_band_hz`` excites frequencies above the
    coupled model's band, where the truncated modal rail is rigid (measured on the
    default preset with 0.15 m waves: 24 % of the contact samples lost contact, 1 MN
    peaks). Returns a copy; ``wavelength_min_m`` is the larger of the configured one
    and speed / band (m).
    """
    out = dict(unevenness)
    out["wavelength_min_m"] = max(float(out["wavelength_min_m"]), float(speed_m_s) / float(f_band_hz))
    return out


def train_run(cfg: Mapping, system_key: str, case: Mapping) -> dict:
    """What one train passage depends on: the system, the train, its speed (m/s), the
    clamped unevenness, the time and contact settings, and the run-in (m) before the
    model (:data:`railvib.config.RUN_IN_M`). ``case`` is a resolved case
    (:func:`railvib.config.case_config`'s ``case`` block)."""
    f_band = float(cfg["ground_mesh"]["f_max_hz"]["track_ground_coupling"])
    return dict(system=system_key, train=case["train"], speed_m_s=float(case["speed_m_s"]),
                unevenness=clamped_unevenness(case["unevenness"], case["speed_m_s"], f_band),
                time=dict(cfg["time"]), contact=dict(cfg["contact"]), run_in_m=rvconfig.RUN_IN_M)


def family_signature(layers, extra=()) -> tuple:
    """The layers ``[(t, E, nu, rho)]`` with E and rho relative to the first layer's (12
    significant digits), and ``extra`` (a trench's edges and the lateral grid): grounds
    with equal signatures differ by one factor on every layer's E and one on every
    layer's rho."""
    _, e1, _, rho1 = layers[0]
    return tuple((t, float(f"{E / e1:.12g}"), nu, float(f"{rho / rho1:.12g}")) for t, E, nu, rho in layers) \
        + tuple(extra)


def add_ground_families(grounds: dict) -> dict:
    """Mark each ground with the member of its family it is scaled from.

    Sec. 3.11 on the whole ground: E x a and rho x b in every layer give K -> a K and
    M -> b M for the whole coupled, fixed ground (the constraints do not depend on the
    material), so its modes are the scaled modes of any other member of its family.
    Each family's softest member (lowest E_1 / rho_1, then the lowest key) is fixed from
    its layers; its modes scaled up cover every stiffer member's band, so those are
    scaled from it (rule ``scale_ground``), not coupled and fixed again.

    Parameters
    ----------
    grounds : dict
        ``{key: {"layers": [(t, E, nu, rho)], ...}}``; updated in place.

    Returns
    -------
    dict
        ``grounds``, each entry with ``base`` (the key it is scaled from, itself for
        the fixed one), ``E_ratio`` and ``rho_ratio`` (its first layer's E and rho over
        the base's).
    """
    families = {}
    for key, entry in grounds.items():
        extra = (repr(entry.get("trench")), entry.get("spacing_x"))
        families.setdefault(family_signature(entry["layers"], extra), []).append(key)
    for keys in families.values():
        base = min(keys, key=lambda k: (grounds[k]["layers"][0][1] / grounds[k]["layers"][0][3], k))
        _, e_b, _, rho_b = grounds[base]["layers"][0]
        for k in keys:
            _, e_k, _, rho_k = grounds[k]["layers"][0]
            grounds[k].update(base=base, E_ratio=e_k / e_b, rho_ratio=rho_k / rho_b)
    return grounds


def mesh_study_layer_specs(cfg: Mapping) -> dict:
    """Layer analyses of the mesh study (Sec. 4.6), ``{formatted spacing: naming.LayerSpec}``,
    one per in-plane spacing of ``mesh_study.spacings_m``."""
    ms = cfg["mesh_study"]
    lx, ly, lz = ms["size_m"]
    hz = lz / ms["nz_cells"]
    return {naming.fmt(h): naming.LayerSpec((lx, ly, lz), (h, h, hz), ms["youngs_modulus_pa"], ms["poisson_ratio"],
                                            ms["density_kg_m3"], ms["f_max_hz"])
            for h in ms["spacings_m"]}


def mesh_study_layers(cfg: Mapping) -> dict:
    """Layer ids of the mesh study (Sec. 4.6), ``{formatted spacing: id}``, one per
    in-plane spacing of ``mesh_study.spacings_m``."""
    return {h: naming.layer_id(spec) for h, spec in mesh_study_layer_specs(cfg).items()}


def receiver_points(cfg: Mapping) -> list:
    """Receivers ``[[x, y]]`` (m): each distance of ``receivers.distances_m`` at
    ``y_fraction`` of the ground's length."""
    r = cfg["receivers"]
    y = r["y_fraction"] * cfg["ground_mesh"]["size_y_m"]
    return [[d, y] for d in r["distances_m"]]


def track_footprint_half_width(cfg: Mapping) -> float:
    """Largest half width (m) of any configured track's bottom (subgrade or embankment),
    at least 1 m."""
    widths = [1.0]
    for layout in cfg["tracks"]["layouts"].values():
        if isinstance(layout, dict) and "subgrade" in layout:
            widths.append(layout["subgrade"]["bottom_width_m"] / 2)
    for emb in (cfg["tracks"].get("embankments") or {}).values():
        if isinstance(emb, dict) and "bottom_width_m" in emb:
            widths.append(emb["bottom_width_m"] / 2)
    return max(widths)


def ground_sets(layers, size_x_m: float, edges=None) -> list:
    """The blocks of a ground, top to bottom: ``{name, i (layer index), x0 (m), width (m),
    held_x0, depth (m)}``. Plain: one block per layer (``layer_<k>``). With a trench
    (``edges`` = [inner, outer] m from the track centre): layer 1 as the two blocks of
    :func:`railvib.trenchplan.trench_blocks`."""
    depths = [sum(l[0] for l in layers[:i]) for i in range(len(layers))]
    sets = [dict(name=f"layer_{i + 1}", i=i, x0=0.0, width=float(size_x_m), held_x0=True, depth=depths[i])
            for i in range(len(layers))]
    if edges:
        blocks = trenchplan.trench_blocks(float(size_x_m), *edges)
        sets = [dict(name=b.name, i=0, x0=b.x0_m, width=b.width_m, held_x0=b.held_x0, depth=0.0)
                for b in blocks] + sets[1:]
    return sets


def _layer_tuple(layer: Mapping) -> tuple:
    return (float(layer["thickness_m"]), float(layer["youngs_modulus_pa"]), float(layer["poisson_ratio"]),
            float(layer["density_kg_m3"]))


# ------------------------------------------------------------------ the plan of one config
class Plan:
    """Every stage file of every study case of one validated config.

    Parameters
    ----------
    cfg : Mapping
        A config that passed :func:`railvib.config.validate_config`.

    Attributes
    ----------
    cases : dict
        ``{(study, case): resolved case}`` (:func:`railvib.config.case_config`'s
        ``case`` block), every explicit case in config order.
    grounds : dict
        ``{ground key: {layers: [(t, E, nu, rho)], alpha_1_s: Rayleigh alpha (1/s),
        cases: [(study, case)], beta_s_of_case: {(study, case): Rayleigh beta (s)}, base, E_ratio,
        rho_ratio, sets (:func:`ground_sets`), spacing_x (m), trench ([inner, outer] m or
        None)}}``. The key holds only what changes the undamped modes (layers, mesh,
        cut-offs, scheme, a trench and its lateral grid), so the stages up to fix_ground
        are shared by cases that differ only in damping; each case's beta enters its file
        names from damp_ground on.
    layer_bases : dict
        ``{(t, nu, width, hx, held_x0): {material: (E, rho), f_max: Hz}}``: one layer
        eigen-analysis per thickness, Poisson's ratio and block (the full width, or a
        layer-1 block beside a trench), its band covering every layer scaled from it.
    tracks : dict
        ``{track key: {inputs, f_max_hz, beta_s, alpha_1_s, cases}}``; a ground-only
        study maps every case to one track key.
    systems, runs : dict
        ``{key: content}`` of the track-ground systems and the train runs.
    run_of_case : dict
        ``{(study, case): run key}``.
    """

    def __init__(self, cfg: Mapping):
        self.cfg = cfg
        self.cases = {(s, c): rvconfig.case_config(cfg, s, c)["case"] for s, c in rvconfig.study_cases(cfg)}
        gm = cfg["ground_mesh"]
        self.fd_scheme = gm.get("fd_scheme", "w-afda")
        """The layers' finite-difference scheme (sbp4 | w-afda)."""
        self.held = gm.get("ground_constraint_points", "lattice") == "all"
        """True when the layers hold the fixed ends and the symmetry plane in their own FD
        problem (ground_constraint_points: all): fix_ground then adds no rows."""
        self.constraint_spacing_m = None if self.held else gm.get("constraint_spacing_m")
        """Lattice spacing (m) of the layer coupling and fixing rows; None: every face point."""
        self.grounds, self.layer_bases = self._ground_registry()
        add_ground_families(self.grounds)
        self.tracks = self._track_registry()
        self.systems, self.runs, self.run_of_case = self._run_registry()
        self._layer_specs = None

    # -------------------------------------------------------------- registries
    def _layer_cut(self, i: int) -> float:
        f = self.cfg["ground_mesh"]["f_max_hz"]
        return f["layer_1"] if i == 0 else f["other_layers"]

    def trench_studies(self) -> set:
        """Studies with a trench case (Sec. 8.3): every case of such a study, the
        trench-free one too, is built on ``ground_mesh.trench_spacing_x_m`` (default the
        in-plane spacing), so that the insertion loss compares grounds of equal grids."""
        return {s for (s, c), cc in self.cases.items() if cc.get("trench")}

    def _ground_registry(self):
        gm = self.cfg["ground_mesh"]
        grounds, bases = {}, {}
        h = float(gm["spacing_m"])
        trench_studies = self.trench_studies()
        for (study, case), cc in self.cases.items():
            soil = cc["soil"]
            layers = [_layer_tuple(layer) for layer in soil["layers"]]
            trench = cc.get("trench")
            edges = list(trenchplan.trench_edges(trench["centre_distance_m"], trench["width_m"])) if trench else None
            hx = float(gm.get("trench_spacing_x_m", h)) if study in trench_studies else h
            betas = {float(layer.get("rayleigh_beta_s", 0.0)) for layer in soil["layers"]}
            if len(betas) > 1:
                raise PlanError(f"studies.{study}.cases.{case}: layers with different rayleigh_beta_s "
                                f"{sorted(betas)} need non-proportional damping, which the ground chain does "
                                "not model")
            spec = dict(layers=layers, mesh=[gm["size_x_m"], gm["size_y_m"], gm["spacing_m"],
                                             gm["nz_cells_per_layer"]],
                        f_max=dict(gm["f_max_hz"]), fd=[self.fd_scheme, gm.get("ground_constraint_points", "lattice")])
            if hx != h:             # a trench study's lateral grid (the other grounds' keys unchanged)
                spec["spacing_x"] = hx
            if edges:
                spec["trench"] = edges
            key = stage_key("g", spec)
            alpha_1_s = float(soil.get("rayleigh_alpha_1_s", 0.0))
            entry = grounds.setdefault(key, dict(layers=layers, alpha_1_s=alpha_1_s, cases=[], beta_s_of_case={},
                                                 spacing_x=hx, trench=edges,
                                                 sets=ground_sets(layers, gm["size_x_m"], edges)))
            if entry["alpha_1_s"] != alpha_1_s:
                first = entry["cases"][0]
                raise PlanError(f"studies.{study}.cases.{case}: soil rayleigh_alpha_1_s = {alpha_1_s} differs from "
                                f"{entry['alpha_1_s']} of studies.{first[0]}.cases.{first[1]}, which has the same "
                                "layers; the damped ground files are keyed by beta only: give both cases the "
                                "same rayleigh_alpha_1_s")
            entry["cases"].append((study, case))
            entry["beta_s_of_case"][(study, case)] = betas.pop()
            for blk in entry["sets"]:
                i = blk["i"]
                t, E, nu, rho = layers[i]
                base = bases.setdefault(self._base_key(entry, blk), dict(material=(E, rho), f_max=0.0))
                e_b, rho_b = base["material"]
                base["f_max"] = max(base["f_max"], layer_band_hz(self._layer_cut(i), E / e_b, rho / rho_b))
        return grounds, bases

    def _track_registry(self):
        cfg = self.cfg
        tracks = {}
        for (study, case), cc in self.cases.items():
            layout = cc["track"]
            inputs = dict(case=dict(track=layout), ground_mesh=dict(size_y_m=cfg["ground_mesh"]["size_y_m"]),
                          track_mesh=dict(cfg["track_mesh"]), receivers=dict(cfg["receivers"]),
                          boundaries=dict(track=cfg["boundaries"]["track"]))
            key = stage_key("t", inputs)
            entry = tracks.setdefault(key, dict(inputs=inputs, f_max_hz=cfg["track_mesh"]["f_max_hz"],
                                                beta_s=float(layout.get("rayleigh_beta_s", 0.0)),
                                                alpha_1_s=float(layout.get("rayleigh_alpha_1_s", 0.0)), cases=[]))
            entry["cases"].append((study, case))
        return tracks

    def _run_registry(self):
        gm = self.cfg["ground_mesh"]
        systems, runs, of_case = {}, {}, {}
        for (study, case), cc in self.cases.items():
            tk = self.track_of(study, case)
            system = dict(ground=self.ground_file(study, case), track=self.track_file(study, case),
                          rail_flexibility=f"results/track/{tk}/rail_flexibility.h5",
                          ground_statics=self.ground_statics_file(self.ground_of(study, case)),
                          f_max_hz=float(gm["f_max_hz"]["track_ground_coupling"]),
                          constraint_spacing_m=gm.get("constraint_spacing_m"))
            if gm.get("track_ground_ties", "lattice") != "lattice":   # (lattice systems keep their keys)
                system.update(track_ground_ties=gm["track_ground_ties"], constraint_spacing_m=None)
            skey = stage_key("s", system)
            systems.setdefault(skey, system)
            run = train_run(self.cfg, skey, cc)
            rkey = stage_key("r", run)
            runs.setdefault(rkey, run)
            of_case[(study, case)] = rkey
        return systems, runs, of_case

    # -------------------------------------------------------------- lookups
    def _entry(self, registry: dict, what: str, key: str) -> dict:
        try:
            return registry[key]
        except KeyError:
            raise PlanError(f"unknown {what} {key!r}; the config defines {sorted(registry)}") from None

    def ground_entry(self, key: str) -> dict:
        """The :attr:`grounds` entry of ground ``key``; PlanError naming the known keys."""
        return self._entry(self.grounds, "ground", key)

    def track_entry(self, key: str) -> dict:
        """The :attr:`tracks` entry of track ``key``; PlanError naming the known keys."""
        return self._entry(self.tracks, "track", key)

    def system_entry(self, key: str) -> dict:
        """The :attr:`systems` entry of track-ground system ``key``; PlanError naming the known keys."""
        return self._entry(self.systems, "track-ground system", key)

    def system_track(self, key: str) -> str:
        """The key of the track that track-ground system ``key`` is built on."""
        return PurePosixPath(self.system_entry(key)["track"]).parent.name

    def run_entry(self, key: str) -> dict:
        """The :attr:`runs` entry of train run ``key``; PlanError naming the known keys."""
        return self._entry(self.runs, "train run", key)

    def ground_of(self, study: str, case: str) -> str:
        """The key of the ground a case is built on; PlanError for an unknown case."""
        for key, entry in self.grounds.items():
            if (study, case) in entry["cases"]:
                return key
        raise PlanError(f"no ground for study {study!r} case {case!r}")

    def track_of(self, study: str, case: str) -> str:
        """The key of the track a case is built on; PlanError for an unknown case."""
        for key, entry in self.tracks.items():
            if (study, case) in entry["cases"]:
                return key
        raise PlanError(f"no track for study {study!r} case {case!r}")

    def study_cases_of(self, study: str) -> list:
        """The case labels of a study with explicit cases, in config order."""
        cases = [c for s, c in self.cases if s == study]
        if not cases:
            known = sorted(s for s, d in self.cfg["studies"].items() if d.get("cases"))
            raise PlanError(f"unknown study {study!r} (no cases in the config); the studies with cases: {known}")
        return cases

    # -------------------------------------------------------------- the ground chain
    def fixed_grounds(self) -> list:
        """Grounds fixed from their layers (rule fix_ground), sorted."""
        return sorted(k for k, e in self.grounds.items() if e["base"] == k)

    def scaled_grounds(self) -> list:
        """Grounds scaled from their family's fixed ground (rule scale_ground), sorted."""
        return sorted(k for k, e in self.grounds.items() if e["base"] != k)

    @staticmethod
    def _base_key(entry: dict, blk: dict) -> tuple:
        """Key of the base eigen-analysis of a block of a ground: (t, nu, width, hx, held_x0)."""
        t, _, nu, _ = entry["layers"][blk["i"]]
        return (t, nu, blk["width"], entry["spacing_x"], blk["held_x0"])

    def trench_problem(self, key: str) -> str | None:
        """Why the trench ground ``key`` cannot be built on this config (None when it can,
        or for a plain ground): its blocks need the sbp4 layers held and coupled at every
        point, their edges on the lateral grid and at least 8 cells each
        (:func:`railvib.trenchplan.check_block_grid`)."""
        entry = self.ground_entry(key)
        if not entry["trench"]:
            return None
        gm = self.cfg["ground_mesh"]
        study, case = entry["cases"][0]
        where = f"the trench ground of studies.{study}.cases.{case} (Sec. 8.3)"
        if self.fd_scheme != "sbp4" or not self.held:
            return (f"{where} needs ground_mesh.fd_scheme = sbp4 and ground_constraint_points = all (got "
                    f"{self.fd_scheme}, {gm.get('ground_constraint_points', 'lattice')}): its blocks are coupled "
                    "to layer 2 at every point of their bottom faces")
        lx, hx = float(gm["size_x_m"]), entry["spacing_x"]
        try:
            trenchplan.check_block_grid(trenchplan.trench_blocks(lx, *entry["trench"]), hx)
        except ValueError as err:
            return f"{where}: {err} (ground_mesh.trench_spacing_x_m = {hx})"
        if abs(lx / hx - round(lx / hx)) * hx > 1e-9:
            return f"{where}: ground_mesh.size_x_m = {lx} is not a multiple of the lateral spacing {hx} m"
        return None

    def base_layer_spec(self, key: str, i: int) -> naming.LayerSpec:
        """The eigen-analysis that block ``i`` (0 = top; a layer, or a layer-1 block beside
        a trench) of ground ``key`` is scaled from; its band rounded up to 0.01 Hz for a
        stable file name. PlanError for a trench ground the config cannot build."""
        gm = self.cfg["ground_mesh"]
        why = self.trench_problem(key)
        if why is not None:
            raise PlanError(why)
        entry = self.ground_entry(key)
        blk = entry["sets"][i]
        t, _, nu, _ = entry["layers"][blk["i"]]
        base = self.layer_bases[self._base_key(entry, blk)]
        e_b, rho_b = base["material"]
        f_b = math.ceil(base["f_max"] * 100) / 100
        enrich = gm.get("constraint_spacing_m") if gm.get("enrichment", True) else None
        if enrich is not None and self.constraint_spacing_m is None:
            enrich = 0.0            # every point of the constrained faces (naming.LayerSpec)
        nz = gm["nz_cells_per_layer"]
        return naming.LayerSpec((blk["width"], gm["size_y_m"], t), (entry["spacing_x"], gm["spacing_m"], t / nz),
                                e_b, nu, rho_b, f_b, enrich, self.fd_scheme, self.held, blk["held_x0"])

    def base_layer_id(self, key: str, i: int) -> str:
        """The layer id (:func:`railvib.naming.layer_id`) of :meth:`base_layer_spec`: the
        layer eigen-analysis that block ``i`` of ground ``key`` is scaled from."""
        return naming.layer_id(self.base_layer_spec(key, i))

    def layer_specs(self) -> dict:
        """Every layer analysis the config asks for, ``{layer id: naming.LayerSpec}``: the
        base analyses of every ground's blocks (layers, or layer-1 blocks beside a trench;
        not of a trench ground the config cannot build, :meth:`trench_problem`) and the
        mesh study's layers."""
        specs = {naming.layer_id(s): s for s in mesh_study_layer_specs(self.cfg).values()}
        for key, entry in self.grounds.items():
            if self.trench_problem(key) is not None:
                continue
            for i in range(len(entry["sets"])):
                spec = self.base_layer_spec(key, i)
                specs[naming.layer_id(spec)] = spec
        return specs

    def layer_spec(self, layer_id: str) -> naming.LayerSpec:
        """The spec of a layer id the config asks for (the id is made from the spec, never
        parsed back); ValueError for any other id."""
        if self._layer_specs is None:
            self._layer_specs = self.layer_specs()
        try:
            return self._layer_specs[layer_id]
        except KeyError:
            raise ValueError(f"layer {layer_id!r} is not a layer analysis of this config; it asks for "
                             f"{sorted(self._layer_specs)}") from None

    def scale_layer_params(self, key: str, i: int) -> dict:
        """What rule scale_layer does to block ``i`` of ground ``key``: its E and rho over
        the base analysis', its depth (m), its name, its cut-off (Hz; None with
        enrichment: every Ritz pair is kept, the band is cut only after fixing) and, for
        the outer block beside a trench, its x position ``x0_m`` (m)."""
        entry = self.ground_entry(key)
        blk = entry["sets"][i]
        _, E, _, rho = entry["layers"][blk["i"]]
        base = self.base_layer_spec(key, i)
        f_cut = None if base.constraint_spacing_m is not None else self._layer_cut(blk["i"])
        out = dict(E_ratio=E / base.youngs_modulus_pa, rho_ratio=rho / base.density_kg_m3,
                   depth_m=blk["depth"], name=blk["name"], f_max_hz=f_cut)
        if blk["x0"]:
            out["x0_m"] = blk["x0"]
        return out

    def ground_layer_files(self, key: str) -> list:
        """The scaled, placed layer files of ground ``key``, one per block, in block order."""
        return [f"results/ground/{key}/layer{i + 1}.h5" for i in range(len(self.ground_entry(key)["sets"]))]

    def ground_interfaces(self, key: str) -> list | None:
        """The coupled face pairs of a trench ground (:func:`railvib.trenchplan.ground_interfaces`);
        None for a plain layered ground (couple_ground couples consecutive layers)."""
        entry = self.ground_entry(key)
        if not entry["trench"]:
            return None
        why = self.trench_problem(key)
        if why is not None:
            raise PlanError(why)
        return [list(p) for p in trenchplan.ground_interfaces([b["name"] for b in entry["sets"]])]

    def ground_statics_file(self, key: str) -> str | None:
        """The full ground's static flexibility under the track (rule ground_statics,
        :mod:`railvib.statics`): held SBP layers joined at every point only (their
        coupled modes then converge to that joined block); None for lattice grounds,
        whose rail keeps the track modes' residual alone."""
        return f"results/ground/{key}/statics.h5" if self.held and self.fd_scheme == "sbp4" else None

    def ground_statics_blocks(self, key: str) -> list:
        """The blocks of ground ``key`` for :func:`railvib.statics.ground_blocks`: size,
        spacing and corner (m), material, and whether the symmetry plane is held."""
        gm = self.cfg["ground_mesh"]
        entry = self.ground_entry(key)
        nz = gm["nz_cells_per_layer"]
        out = []
        for blk in entry["sets"]:
            t, E, nu, rho = entry["layers"][blk["i"]]
            out.append(dict(size_m=[blk["width"], float(gm["size_y_m"]), t],
                            spacing_m=[entry["spacing_x"], float(gm["spacing_m"]), t / nz],
                            offset_m=[blk["x0"], 0.0, blk["depth"]], youngs_modulus_pa=E, poisson_ratio=nu,
                            density_kg_m3=rho, held_x0=bool(blk["held_x0"])))
        return out

    def ground_spacing(self, key: str):
        """In-plane spacing (m) of a ground: one float, or [hx, hy] on a trench study's grid."""
        h = self.cfg["ground_mesh"]["spacing_m"]
        hx = self.ground_entry(key)["spacing_x"]
        return h if hx == h else [hx, h]

    def fix_ground_input(self, key: str) -> list:
        """The held layers' coupled ground (fixing adds no rows), else the layers themselves
        (coupling and fixing rows in one reduction)."""
        return [f"results/ground/{key}/coupled.h5"] if self.held else self.ground_layer_files(key)

    def scale_ground_params(self, key: str) -> dict:
        """What rule scale_ground does to ground ``key``: its E and rho over its family's
        base ground's (:func:`add_ground_families`) and the fixing band it is cut at (Hz)."""
        e = self.ground_entry(key)
        f_fix = self.cfg["ground_mesh"]["f_max_hz"]["ground_fixing"]
        return dict(E_ratio=e["E_ratio"], rho_ratio=e["rho_ratio"], f_max_hz=f_fix, base_f_max_hz=f_fix)

    def scale_ground_input(self, key: str) -> str:
        """The fixed ground of the base that ground ``key`` is scaled from."""
        return f"results/ground/{self.ground_entry(key)['base']}/fixed.h5"

    def ground_materials(self, key: str) -> list:
        """The layers of a ground for its dampers, each named after the block whose far
        side x = L_x it damps (a trench ground's layer 1: the outer block)."""
        entry = self.ground_entry(key)
        lx = float(self.cfg["ground_mesh"]["size_x_m"])
        names = [b["name"] for b in entry["sets"] if b["x0"] + b["width"] >= lx - 1e-9]
        return [dict(name=n, thickness_m=t, youngs_modulus_pa=E, poisson_ratio=nu, density_kg_m3=rho)
                for n, (t, E, nu, rho) in zip(names, entry["layers"])]

    def ground_beta(self, study: str, case: str) -> str:
        """The case's own Rayleigh beta (s) as it appears in its ground file names."""
        return naming.fmt(self.grounds[self.ground_of(study, case)]["beta_s_of_case"][(study, case)])

    def ground_file(self, study: str, case: str) -> str:
        """The finished ground of a case: fixed, damped, absorbing boundary."""
        return f"results/ground/{self.ground_of(study, case)}/absorbing_beta{self.ground_beta(study, case)}.h5"

    def study_grounds(self, study: str) -> list:
        """The finished grounds of a study's cases."""
        return [self.ground_file(s, c) for s, c in self.cases if s == study]

    # -------------------------------------------------------------- track, system, run
    def track_file(self, study: str, case: str) -> str:
        """The finished (damped) track of a case."""
        key = self.track_of(study, case)
        return f"results/track/{key}/damped_beta{naming.fmt(self.tracks[key]['beta_s'])}.h5"

    def cases_of_run(self, key: str) -> list:
        """``study/case`` of every case that the run ``key`` serves, sorted."""
        return sorted(f"{s}/{c}" for (s, c), r in self.run_of_case.items() if r == key)

    def refusal(self, study: str, case: str) -> str | None:
        """Why the chain cannot build a case on this config, or None (a trench case:
        :meth:`trench_problem`)."""
        return self.trench_problem(self.ground_of(study, case))

    def run_indicator_file(self, study: str, case: str) -> str:
        """The indicator table of a case's train run; PlanError if the case is refused."""
        why = self.refusal(study, case)
        if why is not None:
            raise PlanError(why)
        return f"results/response/{self.run_of_case[(study, case)]}_indicators.csv"

    # -------------------------------------------------------------- studies
    def study_refusal(self, study: str) -> str | None:
        """Why a study's target cannot be planned yet (the first refused case), or None."""
        for s, c in self.cases:
            if s == study and self.refusal(s, c) is not None:
                return self.refusal(s, c)
        return None

    def study_files(self, study: str) -> list:
        """Files the study's target makes: its distance figures (PNG and PDF), the figures of
        railvib.figlist (PNG, PDF, CSV; a validation study's difference table) and its table."""
        if study == "mesh_size":
            table = "results/studies/mesh_size/table.csv"
        elif study not in self.cfg["studies"]:
            raise PlanError(f"unknown study {study!r}; the config defines {sorted(self.cfg['studies'])}")
        else:
            table = f"results/studies/{study}/indicators.csv"
        figs = [f"results/figures/{stem}.{ext}" for stem in rvstudies.figure_stems(study) for ext in ("png", "pdf")]
        return figs + rvfiglist.study_files(self.cfg, study) + [table]

    def figure_files(self, study: str) -> list:
        """The figure files (PNG, PDF and CSV) of a study's target."""
        return [f for f in self.study_files(study) if f.startswith("results/figures/")]
