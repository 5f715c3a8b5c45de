# Threads, memory (MB) and run time (min) of the heavy stages, from the sizes of each
# job's problem (railvib.resources: standard library only, calibrated on the recorded
# benchmarks; each function's docstring names the run its constants come from). Each
# heavy stage declares threads from stage_threads(<name>) and its resources from
# **stage_resources(<name>); the values depend on the job's wildcards, so a study's
# softer ground, an embankment track or a longer passage asks for its own.
from railvib import resources as rvres  # noqa: E402


def _ground_key(wc):
    """The ground of a job: its own wildcard, or the one of its system's ground file."""
    if hasattr(wc, "ground"):
        return wc.ground
    system = system_entry(wc.system if hasattr(wc, "system") else run_entry(wc.run)["system"])
    return system["ground"].split("/")[2]


def _ground_sizes(key):
    gm = config["ground_mesh"]
    entry = ground_entry(key)
    layers = entry["layers"]
    # a trench study's ground: its finer lateral spacing for both plan directions (an
    # upper bound of the chain DOFs) and one spec per block (the layer-1 blocks too)
    mesh = dict(
        size_x_m=gm["size_x_m"],
        size_y_m=gm["size_y_m"],
        spacing_m=min(gm["spacing_m"], entry["spacing_x"]),
        nz_cells_per_layer=gm["nz_cells_per_layer"],
        fd_scheme=fd_scheme(),
        f_fix_hz=gm["f_max_hz"]["ground_fixing"],
        f_couple_hz=gm["f_max_hz"]["ground_coupling"],
        materials=layers,
    )
    specs = [base_layer_spec(key, i).as_dict() for i in range(len(entry["sets"]))]
    return specs, mesh, rvres.ground_sizes(specs, mesh, ground_held())


def _track_sizes(key):
    inputs = track_entry(key)["inputs"]
    tm = inputs["track_mesh"]
    emb = inputs["case"]["track"].get("embankment") or {}
    area = float(emb["height_m"]) * (float(emb["top_width_m"]) + float(emb["bottom_width_m"])) / 4 if emb else 0.0
    length = float(inputs["ground_mesh"]["size_y_m"])
    dofs = rvres.track_dofs(length, tm["element_size_m"], area, tm.get("embankment_element_size_m"))
    return dict(
        dofs=dofs,
        embankment=bool(emb),
        modes=rvres.track_mode_count(length, track_entry(key)["f_max_hz"], bool(emb)),
        rail_nodes=rvres.rail_nodes(length, tm["element_size_m"]),
    )


def _track_key(wc):
    if hasattr(wc, "track"):
        return wc.track
    system = system_entry(wc.system if hasattr(wc, "system") else run_entry(wc.run)["system"])
    return system["track"].split("/")[2]


def stage_request(stage, wc):
    """The rvres.Request of one job of a heavy stage (its wildcards wc)."""
    threads = solver_threads()
    if stage == "layer_eigen":
        return rvres.layer_eigen(layer_spec(wc.layer).as_dict(), threads)
    if stage == "scale_layer":
        return rvres.scale_layer(base_layer_spec(wc.ground, int(wc.i) - 1).as_dict())
    if stage in ("couple_ground", "fix_ground"):
        specs, mesh, _ = _ground_sizes(wc.ground)
        return rvres.couple_or_fix_ground(specs, mesh, ground_held(), stage, threads)
    if stage in ("scale_ground", "damp_ground", "boundary_damp_ground"):
        g = _ground_sizes(wc.ground)[2]
        if stage == "boundary_damp_ground":
            return rvres.boundary_damp_ground(g["fixed"], g["chain"], threads)
        return getattr(rvres, stage)(g["fixed"], g["chain"], g["sides"])
    if stage == "ground_statics":
        return rvres.ground_statics(ground_statics_blocks(wc))
    if stage == "rail_statics":
        t = _track_sizes(system_track(wc.system))
        return rvres.rail_statics(t["dofs"], t["embankment"])
    if stage in ("track_modes", "rail_flexibility", "damp_track"):
        t = _track_sizes(wc.track)
        if stage == "track_modes":
            return rvres.track_modes(t["dofs"], t["embankment"], threads)
        if stage == "rail_flexibility":
            return rvres.rail_flexibility(t["dofs"], t["embankment"])
        return rvres.damp_track(t["modes"], t["dofs"])
    g = _ground_sizes(_ground_key(wc))[2]
    t = _track_sizes(_track_key(wc))
    receivers = len(config["receivers"]["distances_m"])
    if stage == "couple_track":
        return rvres.couple_track(g["fixed"], t["modes"], g["chain"], threads)
    if stage == "irf":
        return rvres.irf(g["fixed"] + t["modes"], t["rail_nodes"], receivers)
    if stage == "response":
        run = run_entry(wc.run)
        steps = float(run["time"]["duration_s"]) / float(run["time"]["step_s"])
        return rvres.response(
            g["fixed"] + t["modes"], t["rail_nodes"], steps, len(rvconfig.train_axle_positions(run["train"])), receivers
        )
    raise ValueError(f"no resource model for stage {stage!r}")


def stage_threads(stage):
    """threads: of a heavy stage (config solver.threads, else the cores given)."""
    return solver_threads() if stage in rvres.MULTI_THREADED else 1


def stage_resources(stage):
    """resources: of a heavy stage, each a function of the job's wildcards."""
    return dict(mem_mb=lambda wc: stage_request(stage, wc).mem_mb, runtime=lambda wc: stage_request(stage, wc).runtime)
