"""Threads, memory and run time of the workflow's heavy stages, from the sizes of the problem.

Every heavy rule declares ``threads`` and ``resources: mem_mb, runtime`` (runtime in
minutes, Snakemake's and the SLURM executor's unit) from the functions here, so that
``snakemake -c2 --resources mem_mb=22000`` never starts two jobs that together would not
fit, and a cluster scheduler receives requests that match the job. Standard library
only: the workflow calls these while it parses (``snakemake -n`` stays instant).

How a request is made
---------------------
Each stage has one *dominant size*, computed from the preset's sizes without numpy:
the DOFs of a layer's FD grid (:func:`fd_dofs`, exact), the DOFs kept on its faces
(:func:`face_dofs`), the modes below a cut-off (:func:`weyl_modes`, the elastic
counting function times a factor calibrated on the recorded runs), the constraint rows,
the track's FE DOFs (:func:`track_dofs`) and the time steps. Its memory is

    mem = base + c * (dominant array, GB)

with ``c`` calibrated on the recorded thesis-size run of the stage
(``benchmarks/README.md``, ``benchmarks/results.jsonl``) and checked against the default
preset's measured peaks (``python benchmarks/job_peaks.py``, README "Resources"). The
request is that figure times :data:`MEM_MARGIN`, rounded up to 100 MB. The run time is
a calibrated work count (the stage's measured minutes scaled by its sizes) times
:data:`RUNTIME_MARGIN`, at least :data:`MIN_RUNTIME_MIN`: a cluster kills a job that
outlives its request, so the run time is generous, the memory tight (it decides what
runs at once on one machine). Every calibration constant below names the run it comes
from.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from railvib.material import Material

#: Requested memory = estimated peak x this (the peaks are sampled every 1-5 s, the
#: estimates carry the scatter of two presets through one law).
MEM_MARGIN = 1.25
#: Requested run time = estimate x this: the recorded runs vary 1.2-1.9 x between
#: machines (benchmarks/README.md: the same stages on the slow EPYC 23 machine and the
#: faster ones), and a loaded machine is slower still.
RUNTIME_MARGIN = 3.0
#: Floors of any request: a Python stage importing numpy, scipy and h5py and writing a
#: checksummed file uses about 150-300 MB and seconds (default-preset logs).
MIN_MEM_MB = 1000
MIN_RUNTIME_MIN = 10
#: What any process holds before its arrays (interpreter, numpy/scipy/h5py): about
#: 0.3 GB (default-preset jobs, job_peaks.py).
BASE_GB = 0.3

GB = 1e9

#: Rules whose jobs use more than one thread (classes in worker processes, BLAS): they
#: get ``threads: solver.threads`` (else the cores given); the others one thread.
MULTI_THREADED = frozenset({"layer_eigen", "couple_ground", "fix_ground", "boundary_damp_ground", "ground_statics",
                            "track_modes", "couple_track"})


@dataclass(frozen=True)
class Request:
    """What one job asks for: threads, memory in MB, run time in minutes."""

    threads: int
    mem_mb: int
    runtime: int
    estimate_gb: float      #: the estimated peak before the margin
    estimate_min: float     #: the estimated wall time before the margin

    def resources(self) -> dict:
        """The Snakemake ``resources`` of the job: ``mem_mb`` (MB) and ``runtime`` (min)."""
        return dict(mem_mb=self.mem_mb, runtime=self.runtime)


def request(peak_gb: float, minutes: float, threads: int = 1) -> Request:
    """A :class:`Request` from an estimated peak (GB) and wall time (min), margins applied."""
    if not (peak_gb >= 0 and minutes >= 0 and math.isfinite(peak_gb) and math.isfinite(minutes)):
        raise ValueError(f"estimates must be finite and >= 0; got {peak_gb} GB, {minutes} min")
    mem = max(MIN_MEM_MB, 100 * math.ceil(peak_gb * MEM_MARGIN * 1000 / 100))
    run = max(MIN_RUNTIME_MIN, math.ceil(minutes * RUNTIME_MARGIN))
    return Request(int(threads), int(mem), int(run), float(peak_gb), float(minutes))


# --------------------------------------------------------------------------- sizes
def cells(size_m: float, spacing_m: float) -> int:
    """Cells along one axis: the nearest integer to size / spacing (railvib.fdgrid.Grid)."""
    return max(1, int(round(float(size_m) / float(spacing_m))))


def fd_dofs(n_cells: tuple, scheme: str = "w-afda") -> int:
    """Displacement DOFs of a staggered FD block with ``n_cells = (nx, ny, nz)``, exactly
    as :class:`railvib.fdgrid.Grid` lays them out: each component has n + 1 points along
    its own axis and n (W-AFDA) or n + 2 (SBP: the centres and both ends) along the others.
    Thesis layer 1, 38 x 77 x 8 cells, W-AFDA: 74,070."""
    other = 2 if scheme == "sbp4" else 0
    return sum(math.prod(n + 1 if ax == comp else n + other for ax, n in enumerate(n_cells)) for comp in range(3))


def face_dofs(n_cells: tuple) -> int:
    """DOFs kept on the six faces of a layer (three components at each face point):
    3 x 2 (nx ny + ny nz + nx nz) with n + 1 points per axis, an upper bound of the
    layer files' kept DOFs (thesis layer 1: 24,570 against 23,568 kept)."""
    nx, ny, nz = (n + 1 for n in n_cells)
    return 6 * (nx * ny + ny * nz + nx * nz)


def wave_speeds(youngs_modulus_pa: float, poisson_ratio: float, density_kg_m3: float) -> tuple:
    """(c_p, c_s) in m/s of an isotropic solid (:class:`railvib.material.Material`)."""
    mat = Material(youngs_modulus_pa, poisson_ratio, density_kg_m3)
    return mat.p_wave_speed_m_s, mat.shear_wave_speed_m_s


#: Modes below f of an FD layer / Weyl's count of the continuum. W-AFDA from the thesis
#: runs (0.65 m): layer 1 16,578 band modes to 111.81 Hz against Weyl's 9,664 (1.72),
#: layer 3 1,716 to 122.99 Hz against 996 (1.72) (benchmarks/README.md, 2026-12-21
#: run); SBP from the default preset's held layers (README "Resources").
LAYER_WEYL_FACTOR = {"w-afda": 1.72, "sbp4": 2.0}
#: The same for a fixed (or coupled) ground, the layers' counts summed: thesis 11,346
#: modes to 89 Hz against 6,972 (1.63); SBP from the default preset (README "Resources").
GROUND_WEYL_FACTOR = {"w-afda": 1.63, "sbp4": 2.0}


def weyl_modes(volume_m3: float, f_hz: float, c_p: float, c_s: float) -> float:
    """Weyl's count of an elastic body's modes below f: (4 pi / 3) V f^3 (1/c_p^3 + 2/c_s^3)."""
    return 4 * math.pi / 3 * float(volume_m3) * float(f_hz) ** 3 * (1 / c_p ** 3 + 2 / c_s ** 3)


#: Enrichment vectors (railvib.enrich) of a lattice layer per (constrained area /
#: spacing^2), the constrained area one z face, the y ends and the symmetry plane:
#: thesis lattice 1.95 m: layer 1 3,868 (9.5), layer 3 4,180 (9.6); default lattice
#: 3 m: 788 each (10.0 and 9.0), the logs of a CI run of 2026-12-22.
ENRICH_PER_POINT = 10.0


def layer_sizes(spec: dict) -> dict:
    """Sizes of one layer eigen-analysis from its spec (:meth:`railvib.naming.LayerSpec.as_dict`).

    Returns dofs (FD grid), kept (face DOFs), band (estimated modes below f_max),
    enrichment (estimated residual-flexibility vectors), modes (their sum) and sides
    (:func:`shape_sides`).
    """
    size, spacing = spec["size_m"], spec["spacing_m"]
    scheme = spec.get("fd_scheme") or "w-afda"
    n = tuple(cells(s, h) for s, h in zip(size, spacing))
    c_p, c_s = wave_speeds(spec["youngs_modulus_pa"], spec["poisson_ratio"], spec["density_kg_m3"])
    band = LAYER_WEYL_FACTOR.get(scheme, 2.0) * weyl_modes(math.prod(size), spec["f_max_hz"], c_p, c_s)
    s = spec.get("constraint_spacing_m")
    enrichment = 0.0
    lx, ly, lz = size
    if s is not None and float(s) > 0:
        # a lattice: one z face (the interface), the y ends and the symmetry plane
        enrichment = ENRICH_PER_POINT * (lx * ly + 2 * lx * lz + ly * lz) / float(s) ** 2
    elif s is not None:
        # every face point (railvib.naming.ENRICHED_FACES_*): one load per component and
        # point of both z faces, and of the y ends and the symmetry plane unless held
        # (default preset, held 25 x 20 cells: 3,106 load points, this count 3,276)
        px, py, pz = (k + 1 for k in n)
        enrichment = 3.0 * (2 * px * py + (0 if spec.get("held") else 2 * px * pz + py * pz))
    return dict(dofs=fd_dofs(n, scheme), kept=face_dofs(n), band=band, enrichment=enrichment,
                modes=band + enrichment, sides=shape_sides(scheme))


def shape_sides(scheme: str) -> int:
    """Shape arrays a modal set stores: right and left for W-AFDA (non-symmetric K), the
    right ones only for SBP (symmetric: railvib.soil stores no left shapes)."""
    return 1 if scheme == "sbp4" else 2


def shapes_gb(modes: float, dofs: float, sides: int = 2, complex_: bool = False) -> float:
    """GB of real (or complex) mode shapes, right and left (sides = 2)."""
    return float(modes) * float(dofs) * 8 * sides * (2 if complex_ else 1) / GB


# --------------------------------------------------------------------------- stages
def layer_eigen(spec: dict, threads: int = 2) -> Request:
    """``layer_eigen``: the shapes on the kept DOFs, right and left, and the enrichment's
    dense load and Ritz bases on the whole grid: peak = 1.13 x kept shapes + 1.27 x
    (grid DOFs x enrichment vectors x 8 B), fitted through the thesis layers: layer 1
    (20,446 modes on 23,568 kept DOFs, 3,868 enrichment vectors on 74,070: 11.90 GB PSS,
    2026-12-21) and layer 3 (5,896 modes, 4,180 enrichment vectors: 5.95 GB, 2026-12-12).
    Run time ~ modes x grid DOFs on 2 workers: layer 1 1638 s / (20,446 x 74,070) =
    1.08e-6 s (layer 3: 289 s, 0.66e-6 s), plus 1 min."""
    z = layer_sizes(spec)
    peak = BASE_GB + 1.13 * shapes_gb(z["modes"], z["kept"], z["sides"]) + 1.27 * z["dofs"] * z["enrichment"] * 8 / GB
    minutes = 1.0 + 1.1e-6 * z["modes"] * z["dofs"] / 60 * (2.0 / max(1, min(int(threads), 8)))
    return request(peak, minutes, threads)


def scale_layer(spec: dict) -> Request:
    """``scale_layer``: the base layer's file read and the scaled copy written: 1.85 x its
    shapes. Thesis: 14.06 GB PSS for layer 1 (7.71 GB of shapes), 49.4 s for three layers
    (2026-12-21). Run time: 1 min + 5 s per GB of shapes."""
    z = layer_sizes(spec)
    a = shapes_gb(z["modes"], z["kept"], z["sides"])
    return request(BASE_GB + 1.85 * a, 1.0 + 5.0 * a / 60)


def ground_sizes(layers: list, mesh: dict, held: bool) -> dict:
    """Sizes of a ground's coupling and fixing.

    Parameters
    ----------
    layers : list of dict
        One per layer: spec of the layer's base eigen-analysis (as :func:`layer_sizes`).
    mesh : dict
        size_x_m, size_y_m, spacing_m, nz_cells_per_layer, f_fix_hz, f_couple_hz,
        fd_scheme, and the layers' materials as ``materials``: [(t, E, nu, rho)].
    held : bool
        Held layers (every-point coupling, fixing adds no rows).

    Returns stacked (layer modes), rows (constraint rows), layer_gb (their shapes),
    chain (DOFs kept on the surface, far side and bottom), fixed (estimated modes to
    f_fix), coupled (to f_couple) and sides (:func:`shape_sides`).
    """
    per = [layer_sizes(s) for s in layers]
    nx, ny = cells(mesh["size_x_m"], mesh["spacing_m"]), cells(mesh["size_y_m"], mesh["spacing_m"])
    nz = int(mesh["nz_cells_per_layer"]) * len(layers)
    # surface, far side x = L_x and bottom: 3 components each (thesis: 23,585 DOFs)
    chain = 3 * ((nx + 1) * (ny + 1) * 2 + (ny + 1) * (nz + 1))
    scheme = mesh.get("fd_scheme") or "w-afda"

    def count(f):
        total = 0.0
        for t, e, nu, rho in mesh["materials"]:
            c_p, c_s = wave_speeds(e, nu, rho)
            total += weyl_modes(float(mesh["size_x_m"]) * float(mesh["size_y_m"]) * t, f, c_p, c_s)
        return GROUND_WEYL_FACTOR.get(scheme, 2.0) * total

    # constraint rows: three per interface point of each interface (every grid point of a
    # held ground, else the lattice), plus the fixing rows of a lattice ground (three
    # per lattice point of the y ends, u_x on the symmetry plane): thesis 1.95 m lattice
    # 2,211 + 668 (recorded 2,240 + 900), default held ground 3,276 (recorded 3,106)
    lx, ly = float(mesh["size_x_m"]), float(mesh["size_y_m"])
    depth = sum(m[0] for m in mesh["materials"])
    s = None if held else (layers[0].get("constraint_spacing_m") or None)
    if s is None:
        rows = 3.0 * (nx + 1) * (ny + 1) * (len(layers) - 1)
    else:
        rows = (3.0 * (lx / s + 1) * (ly / s + 1) * (len(layers) - 1)
                + 3.0 * 2 * (lx / s + 1) * (depth / s + 1) + (ly / s + 1) * (depth / s + 1))
    return dict(stacked=sum(p["modes"] for p in per), rows=rows,
                layer_gb=sum(shapes_gb(p["modes"], p["kept"], p["sides"]) for p in per),
                chain=chain, fixed=count(mesh["f_fix_hz"]), coupled=count(mesh["f_couple_hz"]),
                sides=shape_sides(scheme))


def couple_or_fix_ground(layers: list, mesh: dict, held: bool, rule: str, threads: int = 2) -> Request:
    """``couple_ground`` and ``fix_ground`` on the layers: the layers' shapes read on the
    rows and DOFs used (0.91 x their shapes), and per mirror class (half the stacked
    modes, half the rows) the dense constraint rows and the Krylov bases of 16
    concurrent slices of 200 eigenvalues (1.5 k + 20 vectors each: railvib.bandsolve).
    Fitted on the thesis fixing (W-AFDA, 1.95 m lattice, 46,788 stacked modes, 17.64 GB
    of layer shapes, 3,140 rows: 18.87 GB PSS in 25.6 min; the coupling 18.51 GB in
    21.6 min, 2026-12-21) and checked on the default held coupling (12,852 modes, 3,106
    rows). Run time ~ stacked modes x modes kept: 1533 s / (46,788 x 11,346) = 2.9e-6 s.
    ``fix_ground`` of held layers reads only the coupled ground (no rows): like
    ``damp_ground``."""
    g = ground_sizes(layers, mesh, held)
    if rule == "fix_ground" and held:
        return damp_ground(g["coupled"], g["chain"], g["sides"])
    kept = g["coupled"] if rule == "couple_ground" else g["fixed"]
    n_class, r_class = g["stacked"] / 2, g["rows"] / 2
    krylov = 16 * (1.5 * 200 + 20) * n_class * 8 * g["sides"] / GB
    peak = BASE_GB + 0.91 * g["layer_gb"] + krylov + r_class * n_class * 8 * g["sides"] / GB
    minutes = 1.0 + 2.9e-6 * g["stacked"] * kept / 60
    return request(peak, minutes, threads)


def scale_ground(modes: float, chain: float, sides: int = 2) -> Request:
    """``scale_ground``: the fixed ground read and its scaled copy written, as
    ``scale_layer``: 1.85 x its shapes (right and left, real). Not run at thesis size;
    the law of ``scale_layer``."""
    a = shapes_gb(modes, chain, sides)
    return request(BASE_GB + 1.85 * a, 1.0 + 5.0 * a / 60)


def damp_ground(modes: float, chain: float, sides: int = 2) -> Request:
    """``damp_ground``: the fixed ground's real shapes in, complex damped shapes out:
    3.1 x the real shapes. Thesis (11,346 modes on 23,585 DOFs, 4.28 GB): 13.20 GB PSS,
    46.4 s (2026-12-21). Run time: 1 min + 15 s per GB."""
    a = shapes_gb(modes, chain, sides)
    return request(BASE_GB + 3.1 * a, 1.0 + 15.0 * a / 60)


def boundary_damp_ground(modes: float, chain: float, threads: int = 2) -> Request:
    """``boundary_damp_ground``: a dense state-space eigenproblem per mirror class of
    about ``modes`` (2 x modes / 2) unknowns; peak 16 x modes^2 doubles. Thesis (11,346
    modes, classes of 11,300 and 11,392): 16.55 GB PSS (1.03 GB per modes^2 doubles),
    24.3 min, of which ``dgeev`` 1,116 s for both classes at once (2026-12-21). Run
    time ~ modes^3: 1459 s / 11,346^3."""
    m = float(modes)
    peak = BASE_GB + 16.0 * m * m * 8 / GB
    minutes = 1.0 + 1459.0 / 60 * (m / 11346.0) ** 3
    return request(peak, minutes, threads)


def track_dofs(length_m: float, element_size_m: float, embankment_area_m2: float = 0.0,
               embankment_element_size_m: float | None = None) -> float:
    """FE DOFs of the track (railvib.track), from two meshed tracks: 47,492 DOFs at
    0.20 m on 20.15 m (default) and 561,176 at 0.10 m on 50.05 m (thesis): DOFs =
    2,357 L (0.2 / h)^2.25 (the mesher refines locally to fit layer heights and
    sleepers, so less than h^-3). An embankment block of half cross-section A (the half model)
    adds 3 x 1.2 x A L / h_e^3 DOFs (the soft embankment of Table 7-12, A = 18.3 m^2: at
    0.20 m 166k more, at 0.50 m 8.8k more; the law gives 166k and 10.6k)."""
    n = 47492.0 / 20.15 * float(length_m) * (0.2 / float(element_size_m)) ** 2.25
    if embankment_area_m2:
        h_e = float(embankment_element_size_m or element_size_m)
        n += 3 * 1.2 * float(embankment_area_m2) * float(length_m) / h_e ** 3
    return n


def track_mode_count(length_m: float, f_max_hz: float, embankment: bool = False) -> float:
    """Track modes below f_max: 55 on the default track (20.15 m, 44 Hz), 648 on the
    thesis track (50.05 m, 110 Hz): 55 (L / 20.15) (f / 44)^1.7; the soft embankment on
    the default preset 233 (x 4.3, taken as 5)."""
    return 55.0 * float(length_m) / 20.15 * (float(f_max_hz) / 44.0) ** 1.7 * (5.0 if embankment else 1.0)


def rail_nodes(length_m: float, element_size_m: float) -> float:
    """Rail nodes of the FE track: L (1 / h + 2.5), the sleepers' nodes between the
    element nodes: default 151 (157 in the files), thesis 626 (618)."""
    return float(length_m) * (1.0 / float(element_size_m) + 2.5)


def track_modes(dofs: float, embankment: bool = False, threads: int = 2) -> Request:
    """``track_modes``: the sparse factorisation of the FE track. Peak ~ DOFs^0.89
    through the default track (47,492 DOFs: 1.10 GB) and the thesis track (561,176 DOFs,
    pypardiso: 9.91 GB); a wide embankment block doubles the fill (the soft embankment at
    0.50 m: 2.13 GB at 56,318 DOFs). Run time ~ DOFs^1.3 through 61 s (default, loaded
    machine) and 23.7 min (thesis); SuperLU at thesis size was not timed (use the
    ``fast`` extra)."""
    r = float(dofs) / 47492.0
    peak = 1.10 * r ** 0.886 * (2.0 if embankment else 1.0)
    minutes = 1.0 * r ** 1.28 * (4.0 if embankment else 1.0)
    return request(peak, minutes, threads)


def rail_flexibility(dofs: float, embankment: bool = False) -> Request:
    """``rail_flexibility``: one sparse LDL^T / LU of the FE track: the default track
    1.75 GB, 38 s; the soft embankment (56,318 DOFs) 1.86 GB, 54 s (benchmarks/README.md;
    the law: 2.29 GB); scaled with the track's factorisation law (``track_modes``), not
    measured at thesis size."""
    r = float(dofs) / 47492.0
    return request(1.75 * r ** 0.886 * (1.1 if embankment else 1.0), 1.0 * r ** 1.28 * (2.0 if embankment else 1.0))


def damp_track(modes: float, dofs: float) -> Request:
    """``damp_track``: the track modes on the DOFs the track keeps (0.18 of its FE DOFs:
    8,257 of 47,492 on the default track, 60,254 of 561,176 on the thesis one), damped
    (complex, right and left), held about 3 times; the dampers' state problem (2 x modes)
    is small."""
    return request(BASE_GB + 3.0 * shapes_gb(modes, 0.18 * float(dofs), complex_=True), 2.0)


def couple_track(ground_modes: float, track_modes: float, chain: float, threads: int = 2) -> Request:
    """``couple_track``: dense real state-space matrices of both parts
    (n = 2 x (ground + track) modes) and the coupled eigenproblem of about that size
    (railvib.damped.couple_damped: E_a, F_a, E_a^-1 F_a, the block-diagonal E and F, the
    null-space bases, the projected pencil, dgeev's copy and its right and left vectors,
    about 14 n x n arrays at once, counted from the code), plus the ground's complex
    shapes. Not measured at thesis size (n about 24,000: about 70 GB); on the default
    preset (n about 600) the request is the 1 GB floor. Run time ~ n^3 from the dense
    eigen-solver's rate at the absorbing boundary (2 x 11,300 state: 1459 s), x 4 (one pencil of
    size n, not two classes at once): (n / (2 x 11,346))^3 x 4."""
    n = 2.0 * (float(ground_modes) + float(track_modes))
    peak = BASE_GB + 14.0 * n * n * 8 / GB + shapes_gb(ground_modes, chain, complex_=True)
    minutes = 1.0 + 1459.0 / 60 * (n / (2 * 11346.0)) ** 3 * 4
    return request(peak, minutes, threads)


def statics_dofs(blocks: list) -> float:
    """FD DOFs of the joined ground of :meth:`railvib.plan.Plan.ground_statics_blocks`
    (three components on about ``(nx + 1)(ny + 1)(nz + 1)`` points per block)."""
    n = 0.0
    for b in blocks:
        cells = [max(1, round(float(s) / float(h))) for s, h in zip(b["size_m"], b["spacing_m"])]
        n += 3.0 * (cells[0] + 1) * (cells[1] + 1) * (cells[2] + 1)
    return n


def ground_statics(blocks: list) -> Request:
    """``ground_statics``: the banded Cholesky factor of the joined ground, ``8 (b + 1) n``
    bytes with the bandwidth b growing as the BFS levels' size, about ``n^(2/3)``;
    measured on the default reference ground (41,864 DOFs, b = 5,760): band 1.93 GB,
    26.7 s (railvib.statics.flexibility_at), held about twice (LAPACK's copy)."""
    r = statics_dofs(blocks) / 44970.0
    band_gb = 1.93 * r ** (5.0 / 3.0)
    return request(BASE_GB + 2.2 * band_gb, 1.0 * r ** (7.0 / 3.0))


def rail_statics(dofs: float, embankment: bool = False) -> Request:
    """``rail_statics``: the track's sparse factor (as ``rail_flexibility``) and its solves
    for the rail and the ground ties (18.8 s on the default reference track)."""
    return rail_flexibility(dofs, embankment)


def irf(modes: float, rail_nodes: float, receivers: int) -> Request:
    """``irf``: the coupled shapes read at the rail and receiver rows, complex, and the
    rail's static residual (rail_nodes^2): small beside the coupled file."""
    a = float(modes) * (2 * float(rail_nodes) + 3 * receivers) * 16 / GB
    return request(BASE_GB + 3.0 * a + 8 * float(rail_nodes) ** 2 * 3 / GB, 1.0 + 1e-9 * float(modes) * rail_nodes)


def response(modes: float, rail_nodes: float, steps: float, axles: int, receivers: int) -> Request:
    """``response``: the modal state (rail and receiver rows, complex) and the time
    histories (8 B x steps x (3 receivers + 6 per axle + 1), twice: railvib.config's
    time.max_response_memory_mb check). Synthetic thesis-size run (10,000 modes, 500 rail
    nodes, 18,000 steps, 26 axles): 0.52 GB, 25.6 s (benchmarks/README.md). Run time ~
    modes x steps: 25.6 s / (10,000 x 18,000), with the contact sub-steps and the health
    repeat at twice the sub-steps (x 3)."""
    rows = 2 * float(rail_nodes) + 3 * receivers
    a = float(modes) * rows * 16 * 3 / GB
    hist = 8.0 * float(steps) * (3 * receivers + 6 * axles + 1) * 2 / GB
    minutes = 0.5 + 3 * 25.6 / 60 * float(modes) * float(steps) / (10000 * 18000)
    return request(BASE_GB + a + hist, minutes)
