"""Argument checks shared by the library's public functions."""

from __future__ import annotations

import numpy as np


def positive(value, name: str) -> float:
    """``value`` as a positive finite float; ValueError naming ``name`` and the value."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive number; got {value!r}") from None
    if not np.isfinite(x) or x <= 0.0:
        raise ValueError(f"{name} must be a positive finite number; got {value!r}")
    return x
