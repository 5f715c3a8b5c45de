# What every rule expects of the stage files it reads (railvib.verify). Each stage rule
# passes its config section as params.section (recorded in its file's provenance, with
# params.code); a rule that reads a stage file gets, as params.expect, the stage, kind,
# section hash and code hash its producer records when run from the current config and
# code. The job checks them before any work. Light imports only (railvib.verify: stdlib).
import re as _re
import types as _types

from railvib import verify as rvverify  # noqa: E402

# stage rule -> the kind of the file it writes (railvib.h5io.write_header)
STAGE_KINDS = {
    "layer_eigen": "ModalSet",
    "scale_layer": "ModalSet",
    "couple_ground": "ModalSet",
    "fix_ground": "ModalSet",
    "scale_ground": "ModalSet",
    "damp_ground": "DampedModalSet",
    "boundary_damp_ground": "DampedModalSet",
    "track_modes": "ModalSet",
    "damp_track": "DampedModalSet",
    "rail_flexibility": "RailFlexibility",
    "ground_statics": "GroundStatics",
    "rail_statics": "RailStatics",
    "couple_track": "DampedModalSet",
    "irf": "ModalIRF",
    "response": "Response",
    "surface_irf": "surface_response",
}


# rules that share an output pattern, told apart by their wildcard constraints
STAGE_WILDCARDS = {"fix_ground": {"ground": FIXED_GROUNDS_RE}, "scale_ground": {"ground": SCALED_GROUNDS_RE}}


# ------------------------------------------------------------------ each stage's config section
def section_layer_eigen(wc):
    return dict(spec=layer_spec(wc.layer).as_dict(), solver=solver_options())


def section_scale_layer(wc):
    return scale_params(wc)


def section_couple_ground(wc):
    out = dict(
        f_max_hz=config["ground_mesh"]["f_max_hz"]["ground_coupling"], constraint_spacing_m=ground_constraint_spacing()
    )
    if ground_interfaces(wc) is not None:  # a trench ground's face pairs (Sec. 8.3)
        out["interfaces"] = ground_interfaces(wc)
    return out


def section_fix_ground(wc):
    return dict(
        f_max_hz=config["ground_mesh"]["f_max_hz"]["ground_fixing"],
        size_y_m=config["ground_mesh"]["size_y_m"],
        constraint_spacing_m=ground_constraint_spacing(),
        held=ground_held(),
    )


def section_scale_ground(wc):
    return dict(scale_ground_params(wc), base=ground_entry(wc.ground)["base"])


def section_damp_ground(wc):
    return dict(beta_s=float(wc.beta), alpha_1_s=ground_entry(wc.ground)["alpha_1_s"])


def section_boundary_damp_ground(wc):
    gm = config["ground_mesh"]
    return dict(
        layers=ground_materials(wc),
        size_x_m=gm["size_x_m"],
        size_y_m=gm["size_y_m"],
        spacing_m=ground_spacing(wc),
        nz_cells=gm["nz_cells_per_layer"],
        receivers_xy_m=receiver_points(),
        track_half_width_m=track_footprint_half_width(),
        scheme=fd_scheme(),
    )


def section_ground_statics(wc):
    return dict(blocks=ground_statics_blocks(wc), track_half_width_m=track_footprint_half_width())


def section_track_modes(wc):
    return dict(inputs=track_entry(wc.track)["inputs"], f_max_hz=track_entry(wc.track)["f_max_hz"])


def section_damp_track(wc):
    return dict(
        inputs=track_entry(wc.track)["inputs"], beta_s=float(wc.beta), alpha_1_s=track_entry(wc.track)["alpha_1_s"]
    )


def section_rail_flexibility(wc):
    return dict(inputs=track_entry(wc.track)["inputs"])


def section_rail_statics(wc):
    return dict(ground_statics=system_entry(wc.system)["ground_statics"], track=system_entry(wc.system)["track"])


def section_couple_track(wc):
    s = system_entry(wc.system)
    out = dict(f_max_hz=s["f_max_hz"], constraint_spacing_m=s["constraint_spacing_m"])
    if "track_ground_ties" in s:  # ties at every point through the residual flexibility
        out["track_ground_ties"] = s["track_ground_ties"]
    return out


def section_irf(wc):
    return dict(system=system_entry(wc.system))


def section_response(wc):
    return dict(run=run_entry(wc.run), health=dict(config["response_health"]))


# ------------------------------------------------------------------ what a consumer expects
def _output_regex(pattern):
    parts = _re.split(r"\{(\w+)(?:,[^}]*)?\}", str(pattern))
    rx = "".join(_re.escape(p) if k % 2 == 0 else f"(?P<{p}>[^/]+)" for k, p in enumerate(parts))
    return _re.compile(rx + r"\Z")


_STAGE_REGEX = {}


def stage_expectation(path):
    """What the stage file `path` must record: the stage, kind, section hash and code hash of
    the rule that writes it (its params.section and params.code), or None for a file no
    stage rule writes."""
    path = str(path)
    found = []
    for name in STAGE_KINDS:
        if name not in _STAGE_REGEX:
            _STAGE_REGEX[name] = _output_regex(getattr(rules, name).output[0])
        m = _STAGE_REGEX[name].match(path)
        if m and all(_re.fullmatch(rx, m.group(w)) for w, rx in STAGE_WILDCARDS.get(name, {}).items()):
            found.append((name, m.groupdict()))
    if not found:
        return None
    if len(found) > 1:
        raise ValueError(f"{path}: written by more than one stage rule ({[n for n, _ in found]})")
    name, wc = found[0]
    params = getattr(rules, name).params
    section = params.section(_types.SimpleNamespace(**wc))
    return rvverify.expectation(name, STAGE_KINDS[name], section, params.code)


def expected_inputs(wildcards, input):
    """params.expect of the rules that read stage files (input path -> stage_expectation)."""
    return {str(p): stage_expectation(p) for p in input}
