"""Modal toolkit: scale, couple, fix, damp and add dampers in modal coordinates.

The public face of the modal operations of thesis Ch. 3 (Secs. 3.4-3.11) as read in
docs/modal.md (left shapes of a non-symmetric operator: docs/wafda.md). Every
operation takes modal sets and returns a NEW object; nothing is modified in place.
Each concept lives in a module of its own, which holds its documentation:

- :mod:`railvib.modalset`: the undamped and damped modal sets (:class:`ModalSet`,
  :class:`DampedModalSet`), their checks, DOF groups, HDF5 files and provenance, and
  the warnings of the operations (:class:`TruncationWarning`, :class:`SpectrumWarning`).
- :mod:`railvib.constraint`: constraint rows in modal coordinates
  (:func:`selection_matrix`), their null and row spaces, the rank tolerance
  :data:`RANK_RTOL`.
- :mod:`railvib.reduce`: constrained reduction of undamped sets (:func:`scale`,
  :func:`couple`, :func:`fix`, :func:`join`; Secs. 3.7-3.8, 3.10-3.11).
- :mod:`railvib.bandsolve`: the band solver of large reductions (bordered
  shift-invert slicing).
- :mod:`railvib.rayleigh`: Rayleigh damping of undamped modes (:func:`damp`, Sec. 3.5).
- :mod:`railvib.pencil`: the damped state-space pencil and its dense ``dgeev``.
- :mod:`railvib.damped`: coupling damped sets (:func:`couple_damped`) and adding
  dampers (:func:`add_dampers`, Sec. 3.9).
"""

from __future__ import annotations

from railvib.constraint import RANK_RTOL, selection_matrix
from railvib.damped import add_dampers, couple_damped
from railvib.modalset import DampedModalSet, ModalSet, SpectrumWarning, TruncationWarning
from railvib.rayleigh import damp
from railvib.reduce import BAND_MARGIN, couple, fix, join, scale

__all__ = [
    "ModalSet", "DampedModalSet", "TruncationWarning", "SpectrumWarning", "scale", "couple", "fix",
    "damp", "add_dampers", "selection_matrix", "join", "couple_damped", "RANK_RTOL", "BAND_MARGIN",
]
