"""Finite-element model of the ballasted track (thesis Sec. 5.3, Tables 7-1, 7-2).

The thesis builds the track in ANSYS (Beam188 rail, Combin14 pads, Solid185
sleepers and layers, Link11 under-sleeper pads / under-ballast mats); this
package builds the same model with scikit-fem hexahedra and a rail beam, and
returns its undamped modes as a :class:`railvib.modalset.ModalSet`.

Public API
----------
``track_modes(track, f_max_hz) -> ModalSet``
    Undamped modes up to ``f_max_hz`` on the kept DOFs (groups "rail",
    "interface", "pad_sleeper", "under_sleeper_pad_top/_bottom",
    "under_ballast_mat_top/_bottom", "receivers").
``assemble_track(spec) -> (K, M, dofs)``
    Constrained sparse stiffness (N/m) and mass (kg) and the DOF bookkeeping
    (:class:`TrackDofs`: ``T`` with ``u_full = T q``, kept DOFs, groups, springs).
``pad_damper_matrix(spec, dofs, which="rail_pad") -> (c_sel, c_n_s_m)``
    Relative-displacement selection across each rail pad (n_d x n_kept) and its
    damping coefficient (Table 7-2: 30e3 N s/m per rail seat, split like the
    stiffness), for :func:`railvib.modal.add_dampers`.
``rail_on_rigid_base(spec) -> (K, M, y)``
    The rail/pad part alone on a rigid base (for checks).
``damp_track(modes, track, beta_s=...) -> DampedModalSet``
    Rayleigh damping (railvib.modal.damp) plus the rail-pad dampers
    (railvib.modal.add_dampers), as Sec. 5.3 prescribes; optionally the
    under-sleeper-pad / under-ballast-mat dampers.
``track_from_case(case_cfg) -> dict``
    The track dict of a case of config/config.yaml (railvib.config.case_config).
``TrackSpec.from_config(dict)``
    Validation; ``ValueError`` names the key, the value and the allowed range.

The track config section (SI units in the key names; all keys optional, the
defaults are :data:`DEFAULT_TRACK` = Tables 7-1 and 7-2)::

    length_m: 50.05            # 77 sleepers x 0.65 m; other spacings are centred
    mesh_size_m: 0.10          # max element edge in the solids (thesis 0.10)
    end_condition: clamped     # thesis: all DOFs fixed on y = 0, length ("sliding": mirror)
    rail_profile: UIC60        # UIC50 | UIC54 | UIC60 (Table 7-9)
    rail_area_m2: null         # null: from the profile
    rail_inertia_m4: null
    rail_youngs_modulus_pa: 2.1e11
    rail_poisson_ratio: 0.25
    rail_density_kg_m3: 7900
    rail_x_m: 0.75             # rail lateral position (ASSUMED, half of ~1.5 m)
    rail_beam: timoshenko      # | euler-bernoulli
    rail_shear_coefficient: 0.4
    pad_stiffness_n_m: 9.0e7   # per rail seat (Table 7-2, 7-10)
    pad_damping_n_s_m: 3.0e4
    pad_thickness_m: 0.010
    sleeper_spacing_m: 0.65
    sleeper_height_m: 0.20
    sleeper_width_m: 2.40      # across the track (full)
    sleeper_length_m: 0.24     # along the track
    sleeper_youngs_modulus_pa: 3.0e10
    sleeper_poisson_ratio: 0.4
    sleeper_density_kg_m3: 2600
    layers:                    # top to bottom, FULL widths
      - {name: ballast, height_m: 0.30, top_width_m: 3.00, bottom_width_m: 3.96,
         youngs_modulus_pa: 8.0e7, poisson_ratio: 0.35, density_kg_m3: 2000}
      - {name: subballast, height_m: 0.30, top_width_m: 3.96, bottom_width_m: 4.92,
         youngs_modulus_pa: 2.0e8, poisson_ratio: 0.35, density_kg_m3: 2000}
      - {name: subgrade, height_m: 0.40, top_width_m: 4.92, bottom_width_m: 6.20,
         youngs_modulus_pa: 1.2e8, poisson_ratio: 0.35, density_kg_m3: 2000}
    embankment: null           # or {height_m: 3, top_width_m: 7, bottom_width_m: 17.4,
                               #     youngs_modulus_pa: 1.5e8, poisson_ratio: 0.3,
                               #     density_kg_m3: 2000, mesh_size_m: null,
                               #     receiver_x_m: [5, 7], receiver_y_m: null (= [length/2])}
    under_sleeper_pad: null    # or {stiffness_n_m: 5.76e7 (per whole sleeper),
                               #     damping_n_s_m: 2.88e6, thickness_m: 0.01,
                               #     tangential_stiffness_ratio: 0.3}
    under_ballast_mat: null    # or {stiffness_n_m: 2.97e9 (full-width total of a
                               #     model reference_length_m = 50.05 m long),
                               #     damping_n_s_m: 1.49e7, thickness_m: 0.01,
                               #     tangential_stiffness_ratio: 0.3, reference_length_m: 50.05}

Coordinates: x lateral (x = 0 the track centre, symmetry plane), y along the
track, z DOWNWARDS with z = 0 at the ground surface: the subgrade (or
embankment) bottom is z = 0 and the rail sits at z = -1.21 m (reference track).
"""

from railvib.track.assemble import (SpringSet, TrackDofs, assemble_track, pad_damper_matrix, pad_layout,
                                    rail_on_rigid_base)
from railvib.track.damping import damp_track, rail_pad_dampers
from railvib.track.fromconfig import track_from_case, track_from_layout
from railvib.track.modes import track_modes
from railvib.track.spec import (DEFAULT_TRACK, EMBANKMENTS, RAIL_PADS, RAIL_PROFILES, TRACK_STIFFNESS_VARIANTS,
                                UNDER_BALLAST_MATS, UNDER_SLEEPER_PADS, VALIDATION_TRACK, TrackSpec, default_track)

__all__ = ["track_modes", "assemble_track", "pad_damper_matrix", "rail_on_rigid_base", "pad_layout",
           "damp_track", "rail_pad_dampers", "track_from_case", "track_from_layout",
           "TrackSpec", "TrackDofs", "SpringSet", "default_track", "DEFAULT_TRACK", "VALIDATION_TRACK",
           "RAIL_PROFILES", "RAIL_PADS", "UNDER_SLEEPER_PADS", "UNDER_BALLAST_MATS", "EMBANKMENTS",
           "TRACK_STIFFNESS_VARIANTS"]
