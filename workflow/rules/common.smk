# Configuration validation and input functions. Imports only light modules
# (railvib.config, railvib.naming: standard library, yaml, jsonschema), so that
# `snakemake -n` stays instant.
import hashlib
import sys
from pathlib import Path

REPO = Path(workflow.basedir)
sys.path.insert(0, str(REPO))

from railvib import codehash  # noqa: E402
from railvib import config as rvconfig  # noqa: E402
from railvib import naming  # noqa: E402

# JSON Schema (workflow/schemas/config.schema.yaml) plus the cross-field checks it
# cannot express; the error names the key path, the value and what is allowed.
# Snakemake reads the --configfile files itself (two equal keys: the last wins); read them
# again with the project's loader, which names the file and line of a duplicate key.
rvconfig.check_config_files(workflow.configfiles)
rvconfig.validate_config(config, REPO.joinpath("workflow", "schemas", "config.schema.yaml"))


wildcard_constraints:
    layer=naming.LAYER_ID_RE,
    ground=r"g[0-9a-f]{10}",
    track=r"t[0-9a-f]{10}",
    system=r"s[0-9a-f]{10}",
    beta=r"[0-9]+(\.[0-9]+)?",
    i=r"[1-9][0-9]*",


# Each stage's `code` param: the hash of every railvib module its script can execute
# (railvib.codehash: an AST walk of the script's imports, no numpy), so that editing
# one of them reruns the stage and everything downstream (docs/snakemake.md), while a
# comment or docstring edit reruns nothing. Keyed by the script's stem.
STAGE_CODE = codehash.script_code_hashes(REPO.joinpath("workflow", "scripts").glob("*.py"), REPO)


def solver_options():
    """Eigen-solver options from config.solver (they do not enter file names)."""
    opts = dict(config.get("solver") or {})
    return {k: opts[k] for k in ("method", "dense_limit", "slice_modes") if k in opts}


def solver_threads():
    return int((config.get("solver") or {}).get("threads", workflow.cores))


# ------------------------------------------------------------------ mesh study (Sec. 4.6)
def mesh_study_layers():
    """Layer ids of the mesh study, one per in-plane spacing (config.mesh_study)."""
    ms = config["mesh_study"]
    lx, ly, lz = ms["size_m"]
    hz = lz / ms["nz_cells"]
    out = {}
    for h in ms["spacings_m"]:
        spec = naming.LayerSpec((lx, ly, lz), (h, h, hz), ms["youngs_modulus_pa"], ms["poisson_ratio"],
                                ms["density_kg_m3"], ms["f_max_hz"])
        out[naming.fmt(h)] = naming.layer_id(spec)
    return out


def layer_file(layer):
    return f"results/layers/{layer}.h5"


FIGURES = {
    "mesh_size": ["fig4-5_mesh_size_frequencies", "fig4-6_mesh_size_convergence"],
}


# The thesis' figures of KB_F,max and PPV against distance, (KB_F,max, PPV) per study,
# from their captions (in the thesis Figure 7-1 is PPV and 7-2 KB_F,max; from 7-7 on the
# KB_F,max figure comes first; 7-9/7-10 repeat 7-7/7-8 by axle load, 7-13 and 7-16 are
# the unevenness profiles and spectra).
DISTANCE_FIGURES = {
    "reference": ("7-2", "7-1"), "vehicle_type": ("7-7", "7-8"), "vehicle_speed": ("7-11", "7-12"),
    "rail_unevenness": ("7-14", "7-15"), "rail_profile": ("7-17", "7-18"),
    "rail_pad_stiffness": ("7-19", "7-20"), "sleeper_spacing": ("7-21", "7-22"),
    "track_stiffness": ("7-23", "7-24"), "embankment": ("7-25", "7-26"), "youngs_modulus": ("7-27", "7-28"),
    "poisson_ratio": ("7-29", "7-30"), "density": ("7-31", "7-32"), "damping_ratio": ("7-33", "7-34"),
    "under_sleeper_pad": ("8-1", "8-2"), "under_ballast_mat": ("8-3", "8-4"), "trench": ("8-5", "8-6"),
}


def distance_figures(study):
    """Figure stems (KB_F,max, PPV) of a study whose figures are indicators against distance."""
    if study not in DISTANCE_FIGURES:
        return []
    kb, ppv = DISTANCE_FIGURES[study]
    return [f"fig{kb}_kbfmax_distance", f"fig{ppv}_ppv_distance"]


def study_targets(study):
    """Files a study target produces: its figures (PNG and PDF) and its table."""
    if study == "mesh_size":
        figs = [f"results/figures/{name}.{ext}" for name in FIGURES[study] for ext in ("png", "pdf")]
        return figs + [f"results/studies/{study}/table.csv"]
    if study not in config["studies"]:
        raise ValueError(f"unknown study {study!r}; the config defines {sorted(config['studies'])}")
    figs = [f"results/figures/{name}.{ext}" for name in distance_figures(study) for ext in ("png", "pdf")]
    return figs + [f"results/studies/{study}/indicators.csv"]


def study_grounds(study):
    """The finished grounds of a study's cases (ground chain only)."""
    return [ground_file(study, case) for st, case in rvconfig.study_cases(config) if st == study]


# ------------------------------------------------------------------ ground chain (Sec. 5.4)
def enrichment_on():
    return bool(config["ground_mesh"].get("enrichment", True)) and config["ground_mesh"].get("constraint_spacing_m")


def fd_scheme():
    """The layers' finite-difference scheme (ground_mesh.fd_scheme: sbp4 | w-afda)."""
    return config["ground_mesh"].get("fd_scheme", "w-afda")


def ground_constraint_spacing():
    """Lattice spacing (m) of the layer coupling and fixing rows; None: every face point
    (ground_mesh.ground_constraint_points: all)."""
    gm = config["ground_mesh"]
    return None if gm.get("ground_constraint_points", "lattice") == "all" else gm.get("constraint_spacing_m")


def ground_held():
    """True when the layers hold the fixed ends and the symmetry plane in their own FD
    problem (ground_constraint_points: all, sbp4): fix_ground then adds no rows."""
    return config["ground_mesh"].get("ground_constraint_points", "lattice") == "all"


def _ground_mesh():
    gm = config["ground_mesh"]
    return gm["size_x_m"], gm["size_y_m"], gm["spacing_m"], gm["nz_cells_per_layer"], gm["f_max_hz"]


def _layer_cut(i):
    f = _ground_mesh()[4]
    return f["layer_1"] if i == 0 else f["other_layers"]


def _layer_tuple(layer):
    return (float(layer["thickness_m"]), float(layer["youngs_modulus_pa"]), float(layer["poisson_ratio"]),
            float(layer["density_kg_m3"]))


def _build_ground_registry():
    """Every ground of every study case, keyed by what changes its modes.

    Returns (grounds, bases):
      grounds[key] = dict(layers=[(t, E, nu, rho)], alpha=..., cases=[(study, case)],
                          betas={(study, case): beta})
      The key holds only what changes the undamped modes (layers, mesh, cut-offs), so
      the stages up to fix_ground are shared by cases that differ only in damping; the
      Rayleigh beta is each case's own (betas) and enters the file names from
      damp_ground on (ground_file). A damping study is one ground key with one
      damped_beta*/absorbing_beta* pair per beta.
      bases[(t, nu)] = dict(material=(E, rho), f_max=...) -- one layer eigen-analysis per
      thickness and Poisson's ratio; every layer of that geometry is obtained from it by
      exact material scaling (Sec. 3.11), so its band covers f_cut / sqrt(E_ratio / rho_ratio).
    """
    lx, ly, h, nz, f = _ground_mesh()
    grounds, bases = {}, {}
    for study, case in rvconfig.study_cases(config):
        soil = rvconfig.case_config(config, study, case)["case"]["soil"]
        layers = [_layer_tuple(l) for l in soil["layers"]]
        betas = {float(l.get("rayleigh_beta_s", 0.0)) for l in soil["layers"]}
        if len(betas) > 1:
            raise ValueError(f"studies.{study}.cases.{case}: layers with different rayleigh_beta_s {sorted(betas)} "
                             "need non-proportional damping, which the ground chain does not model")
        spec = dict(layers=layers, mesh=[lx, ly, h, nz], f_max=dict(f),
                    fd=[fd_scheme(), config["ground_mesh"].get("ground_constraint_points", "lattice")])
        key = f"g{hashlib.sha256(repr(sorted(spec.items())).encode()).hexdigest()[:10]}"
        alpha = float(soil.get("rayleigh_alpha_1_s", 0.0))
        entry = grounds.setdefault(key, dict(layers=layers, alpha=alpha, cases=[], betas={}))
        if entry["alpha"] != alpha:
            first = entry["cases"][0]
            raise ValueError(f"studies.{study}.cases.{case}: soil rayleigh_alpha_1_s = {alpha} differs from "
                             f"{entry['alpha']} of studies.{first[0]}.cases.{first[1]}, which has the same layers; "
                             "the damped ground files are keyed by beta only: give both cases the same "
                             "rayleigh_alpha_1_s")
        entry["cases"].append((study, case))
        # each case's own beta (a soil_set/soil_scale of rayleigh_beta_s must reach damp_ground)
        entry["betas"][(study, case)] = betas.pop()
        for i, (t, E, nu, rho) in enumerate(layers):
            base = bases.setdefault((t, nu), dict(material=(E, rho), f_max=0.0))
            e_b, rho_b = base["material"]
            need = _layer_cut(i) / math.sqrt((E / e_b) / (rho / rho_b))
            base["f_max"] = max(base["f_max"], need)
    return grounds, bases


import math  # noqa: E402


def _family_signature(layers):
    """The layers with E and rho relative to the first layer's (12 significant digits):
    grounds with equal signatures differ by one factor on every layer's E and one on
    every layer's rho."""
    _, e1, _, rho1 = layers[0]
    return tuple((t, float(f"{E / e1:.12g}"), nu, float(f"{rho / rho1:.12g}")) for t, E, nu, rho in layers)


def _add_ground_families(grounds):
    """Sec. 3.11 on the whole ground: E x a and rho x b in every layer give K -> a K and
    M -> b M for the whole coupled, fixed ground (the constraints do not depend on the
    material), so its modes are the scaled modes of any other member of its family.
    Each family's softest member (lowest E_1 / rho_1) is fixed from its layers; its
    modes scaled up cover every stiffer member's band, so those are scaled from it
    (rule scale_ground), not coupled and fixed again. Adds base, E_ratio, rho_ratio to
    each entry."""
    families = {}
    for key, entry in grounds.items():
        families.setdefault(_family_signature(entry["layers"]), []).append(key)
    for keys in families.values():
        base = min(keys, key=lambda k: (grounds[k]["layers"][0][1] / grounds[k]["layers"][0][3], k))
        _, e_b, _, rho_b = grounds[base]["layers"][0]
        for k in keys:
            _, e_k, _, rho_k = grounds[k]["layers"][0]
            grounds[k].update(base=base, E_ratio=e_k / e_b, rho_ratio=rho_k / rho_b)
    return grounds


def _ground_regex(keys):
    return "|".join(sorted(keys)) or "(?!)"


GROUNDS, LAYER_BASES = _build_ground_registry()
GROUNDS = _add_ground_families(GROUNDS)
FIXED_GROUNDS_RE = _ground_regex(k for k, e in GROUNDS.items() if e["base"] == k)
"""Grounds fixed from their layers (fix_ground)."""
SCALED_GROUNDS_RE = _ground_regex(k for k, e in GROUNDS.items() if e["base"] != k)
"""Grounds scaled from their family's fixed ground (scale_ground)."""


def ground_of(study, case):
    for key, entry in GROUNDS.items():
        if (study, case) in entry["cases"]:
            return key
    raise ValueError(f"no ground for study {study!r} case {case!r}")


def ground_entry(key):
    try:
        return GROUNDS[key]
    except KeyError:
        raise ValueError(f"unknown ground {key!r}; the config defines {sorted(GROUNDS)}") from None


def base_layer_id(key, i):
    """Layer id of the eigen-analysis that layer i of ground `key` is scaled from."""
    lx, ly, h, nz, _ = _ground_mesh()
    t, E, nu, rho = ground_entry(key)["layers"][i]
    base = LAYER_BASES[(t, nu)]
    e_b, rho_b = base["material"]
    f_b = math.ceil(base["f_max"] * 100) / 100  # round up to 0.01 Hz for a stable file name
    enrich = config["ground_mesh"].get("constraint_spacing_m") if config["ground_mesh"].get("enrichment", True) else None
    if enrich is not None and ground_constraint_spacing() is None:
        enrich = 0.0            # every point of the constrained faces (naming.LayerSpec)
    return naming.layer_id(naming.LayerSpec((lx, ly, t), (h, h, t / nz), e_b, nu, rho_b, f_b, enrich,
                                            fd_scheme(), ground_held()))


def scale_params(wc):
    i = int(wc.i) - 1
    t, E, nu, rho = ground_entry(wc.ground)["layers"][i]
    base = naming.parse_layer_id(base_layer_id(wc.ground, i))
    depth = sum(l[0] for l in ground_entry(wc.ground)["layers"][:i])
    # with enrichment every Ritz pair is kept (the residual-flexibility vectors lie
    # above the band); the band is cut only after fixing
    f_cut = None if base.constraint_spacing_m is not None else _layer_cut(i)
    return dict(E_ratio=E / base.youngs_modulus_pa, rho_ratio=rho / base.density_kg_m3, depth_m=depth,
                name=f"layer_{i + 1}", f_max_hz=f_cut)


def ground_layers(wc):
    n = len(ground_entry(wc.ground)["layers"])
    return [f"results/ground/{wc.ground}/layer{i + 1}.h5" for i in range(n)]


def scale_ground_params(wc):
    e = ground_entry(wc.ground)
    f_fix = config["ground_mesh"]["f_max_hz"]["ground_fixing"]
    return dict(E_ratio=e["E_ratio"], rho_ratio=e["rho_ratio"], f_max_hz=f_fix, base_f_max_hz=f_fix)


def scale_ground_input(wc):
    return f"results/ground/{ground_entry(wc.ground)['base']}/fixed.h5"


def fix_ground_input(wc):
    """The held layers' coupled ground (fixing adds no rows), else the layers themselves
    (coupling and fixing rows in one reduction)."""
    return [f"results/ground/{wc.ground}/coupled.h5"] if ground_held() else ground_layers(wc)


def ground_materials(wc):
    return [dict(name=f"layer_{i + 1}", thickness_m=t, youngs_modulus_pa=E, poisson_ratio=nu, density_kg_m3=rho)
            for i, (t, E, nu, rho) in enumerate(ground_entry(wc.ground)["layers"])]


def ground_beta(study, case):
    """The case's own Rayleigh beta (s) as it appears in its ground file names."""
    return naming.fmt(GROUNDS[ground_of(study, case)]["betas"][(study, case)])


def ground_file(study, case):
    """The finished ground of a case: fixed, damped, absorbing boundary."""
    return f"results/ground/{ground_of(study, case)}/absorbing_beta{ground_beta(study, case)}.h5"


def receiver_points():
    r = config["receivers"]
    y = r["y_fraction"] * config["ground_mesh"]["size_y_m"]
    return [[d, y] for d in r["distances_m"]]


def track_footprint_half_width():
    """Largest half width (m) of any configured track's bottom (subgrade or embankment)."""
    widths = [1.0]
    for layout in config["tracks"]["layouts"].values():
        if isinstance(layout, dict) and "subgrade" in layout:
            widths.append(layout["subgrade"]["bottom_width_m"] / 2)
    for emb in (config["tracks"].get("embankments") or {}).values():
        if isinstance(emb, dict) and "bottom_width_m" in emb:
            widths.append(emb["bottom_width_m"] / 2)
    return max(widths)


# ------------------------------------------------------------------ track (Sec. 5.3)
def _build_track_registry():
    """Every track of every study case, keyed by the config data that define its FE model.

    A ground-only study maps every case to the same track key, so the track is
    computed once; a track study (profile, pad, spacing, substructure, embankment,
    USP, UBM) gets one key per case. The stage resolves the FE description with
    railvib.track.fromconfig.track_from_case at run time (no heavy import here).
    """
    import json

    tracks = {}
    for study, case in rvconfig.study_cases(config):
        cc = rvconfig.case_config(config, study, case)
        layout = cc["case"]["track"]
        inputs = dict(case=dict(track=layout), ground_mesh=dict(size_y_m=config["ground_mesh"]["size_y_m"]),
                      track_mesh=dict(config["track_mesh"]), receivers=dict(config["receivers"]),
                      boundaries=dict(track=config["boundaries"]["track"]))
        key = f"t{hashlib.sha256(json.dumps(inputs, sort_keys=True).encode()).hexdigest()[:10]}"
        entry = tracks.setdefault(key, dict(inputs=inputs, f_max_hz=config["track_mesh"]["f_max_hz"],
                                            beta_s=float(layout.get("rayleigh_beta_s", 0.0)),
                                            alpha_1_s=float(layout.get("rayleigh_alpha_1_s", 0.0)), cases=[]))
        entry["cases"].append((study, case))
    return tracks


TRACKS = _build_track_registry()


def track_entry(key):
    try:
        return TRACKS[key]
    except KeyError:
        raise ValueError(f"unknown track {key!r}; the config defines {sorted(TRACKS)}") from None


def track_of(study, case):
    for key, entry in TRACKS.items():
        if (study, case) in entry["cases"]:
            return key
    raise ValueError(f"no track for study {study!r} case {case!r}")


def track_file(study, case):
    key = track_of(study, case)
    return f"results/track/{key}/damped_beta{naming.fmt(TRACKS[key]['beta_s'])}.h5"


# ------------------------------------------------------------------ track-ground system and response (Sec. 5.4-5.6)
def _content_key(prefix, obj):
    import json

    return prefix + hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:10]


# The first axle starts this far before the model (y = 0); the unevenness fades in over
# its first half, so every run starts in static equilibrium (railvib.response.simulate).
RUN_IN_M = rvconfig.RUN_IN_M


def _build_run_registry():
    """Every (study, case) -> its coupled system and its train run, keyed by content.

    A system is the (absorbing ground, damped track) pair plus the coupling settings; a
    run is a system plus the train, speed, unevenness, time step, duration and contact.
    Studies that share a case (every study's `reference`) share its files.
    """
    systems, runs, of_case = {}, {}, {}
    gm = config["ground_mesh"]
    for study, case in rvconfig.study_cases(config):
        if study in ("mesh_size",) or not config["studies"][study].get("cases"):
            continue
        ground = ground_file(study, case)
        tk = track_of(study, case)
        system = dict(ground=ground, track=track_file(study, case),
                      rail_flexibility=f"results/track/{tk}/rail_flexibility.h5",
                      f_max_hz=float(gm["f_max_hz"]["track_ground_coupling"]),
                      constraint_spacing_m=gm.get("constraint_spacing_m"))
        skey = _content_key("s", system)
        systems.setdefault(skey, system)
        cc = rvconfig.case_config(config, study, case)["case"]
        # unevenness shorter than speed / f_band excites frequencies above the coupled
        # model's band, where the truncated modal rail is rigid (measured on the default
        # preset with 0.15 m waves: 24 % of the contact samples lost contact, 1 MN peaks)
        unev = dict(cc["unevenness"])
        unev["wavelength_min_m"] = max(float(unev["wavelength_min_m"]),
                                       float(cc["speed_m_s"]) / float(gm["f_max_hz"]["track_ground_coupling"]))
        run = dict(system=skey, train=cc["train"], speed_m_s=float(cc["speed_m_s"]),
                   unevenness=unev, time=dict(config["time"]), contact=dict(config["contact"]),
                   run_in_m=RUN_IN_M)
        rkey = _content_key("r", run)
        runs.setdefault(rkey, run)
        of_case[(study, case)] = rkey
    return systems, runs, of_case


SYSTEMS, RUNS, RUN_OF_CASE = _build_run_registry()


def system_entry(key):
    try:
        return SYSTEMS[key]
    except KeyError:
        raise ValueError(f"unknown track-ground system {key!r}; the config defines {sorted(SYSTEMS)}") from None


def run_entry(key):
    try:
        return RUNS[key]
    except KeyError:
        raise ValueError(f"unknown train run {key!r}; the config defines {sorted(RUNS)}") from None


def run_indicator_file(study, case):
    cc = rvconfig.case_config(config, study, case)["case"]
    if cc.get("trench"):
        raise ValueError(f"studies.{study}.cases.{case}: a trench "
                         "needs the trench ground of Sec. 8.3 (layer 1 split around the trench), which the "
                         "ground chain does not build yet; the response would silently ignore the trench")
    return f"results/response/{RUN_OF_CASE[(study, case)]}_indicators.csv"


def study_cases_of(study):
    cases = [c for s, c in rvconfig.study_cases(config) if s == study]
    if not cases:
        known = sorted(s for s, d in config["studies"].items() if d.get("cases"))
        raise ValueError(f"unknown study {study!r} (no cases in the config); the studies with cases: {known}")
    return cases
