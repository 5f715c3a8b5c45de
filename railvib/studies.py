"""The thesis' studies: the one list of them, each with its target rule and figures.

Every other list of studies derives from :data:`STUDIES`: :mod:`railvib.config`
accepts exactly these keys under ``studies:`` (in this order in ``config/config.yaml``),
the workflow makes one target rule per entry (``workflow/rules/studies.smk``) and
``all`` and ``figures`` from them, ``.ci/run`` dry-runs every target rule, and the
README's Targets section lists them.

This module is imported while Snakemake parses the workflow: standard library only.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["STUDIES", "STUDY_NAMES", "Study", "figure_stems", "study"]


@dataclass(frozen=True)
class Study:
    """One study of the thesis.

    Parameters
    ----------
    name : str
        Its key under ``studies:`` in the config.
    target : str
        The target rule that makes it: ``snakemake -c2 <target>``.
    distance_figures : (str, str) or None
        Thesis figure numbers of KB_F,max and of PPV against distance from the track
        (``("7-27", "7-28")`` draws ``fig7-27_kbfmax_distance`` and
        ``fig7-28_ppv_distance``); None for a study drawn otherwise.
    figures : tuple of str
        Stems of the other figures it draws (``results/figures/<stem>.png`` and
        ``.pdf``).
    """

    name: str
    target: str
    distance_figures: tuple[str, str] | None = None
    figures: tuple[str, ...] = ()


# The distance figures' numbers from the thesis' captions: Figure 7-1 is PPV and 7-2
# KB_F,max; from 7-7 on the KB_F,max figure comes first (7-9/7-10 repeat 7-7/7-8 by axle
# load, 7-13 and 7-16 are the unevenness profiles and spectra).
STUDIES = (
    Study("reference", "study_reference", ("7-2", "7-1")),
    Study("validation_leuze_2012", "validation_leuze"),
    Study("validation_mevergnies_2005", "validation_mevergnies"),
    Study("mesh_size", "study_mesh_size",
          figures=("fig4-5_mesh_size_frequencies", "fig4-6_mesh_size_convergence")),
    Study("vehicle_type", "study_vehicle_type", ("7-7", "7-8")),
    Study("vehicle_speed", "study_vehicle_speed", ("7-11", "7-12")),
    Study("rail_unevenness", "study_rail_unevenness", ("7-14", "7-15")),
    Study("rail_profile", "study_rail_profile", ("7-17", "7-18")),
    Study("rail_pad_stiffness", "study_rail_pad_stiffness", ("7-19", "7-20")),
    Study("sleeper_spacing", "study_sleeper_spacing", ("7-21", "7-22")),
    Study("track_stiffness", "study_track_stiffness", ("7-23", "7-24")),
    Study("embankment", "study_embankment", ("7-25", "7-26")),
    Study("youngs_modulus", "study_youngs_modulus", ("7-27", "7-28")),
    Study("poisson_ratio", "study_poisson_ratio", ("7-29", "7-30")),
    Study("density", "study_density", ("7-31", "7-32")),
    Study("damping_ratio", "study_damping_ratio", ("7-33", "7-34")),
    Study("under_sleeper_pad", "study_under_sleeper_pad", ("8-1", "8-2")),
    Study("under_ballast_mat", "study_under_ballast_mat", ("8-3", "8-4")),
    Study("trench", "study_trench", ("8-5", "8-6")),
)

#: The study names, in the order of ``config/config.yaml``.
STUDY_NAMES = tuple(s.name for s in STUDIES)

_BY_NAME = {s.name: s for s in STUDIES}


def study(name: str) -> Study:
    """The :class:`Study` named ``name``; ValueError naming the known studies if none."""
    try:
        return _BY_NAME[name]
    except KeyError:
        raise ValueError(f"unknown study {name!r}; known: {', '.join(STUDY_NAMES)}") from None


def figure_stems(name: str) -> list[str]:
    """Stems of every figure the study ``name`` draws: the distance figures
    (KB_F,max first) then its others."""
    s = study(name)
    out = []
    if s.distance_figures is not None:
        kb, ppv = s.distance_figures
        out += [f"fig{kb}_kbfmax_distance", f"fig{ppv}_ppv_distance"]
    return out + list(s.figures)
