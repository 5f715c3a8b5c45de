"""Argument checks shared by the library's public functions."""

from __future__ import annotations

import numpy as np


def positive(value, name: str, unit: str | None = None) -> float:
    """``value`` as a positive finite float; ValueError naming ``name``, the value and,
    if given, the unit."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        x = None
    if unit is not None:
        if x is None or not np.isfinite(x) or x <= 0.0:
            raise ValueError(f"{name} must be a finite positive number in {unit}; got {value!r}")
        return x
    if x is None:
        raise ValueError(f"{name} must be a positive number; got {value!r}")
    if not np.isfinite(x) or x <= 0.0:
        raise ValueError(f"{name} must be a positive finite number; got {value!r}")
    return x


def nonnegative(value, name: str, unit: str) -> float:
    """``value`` as a finite float >= 0; ValueError naming ``name``, the value and the unit."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        x = None
    if x is None or not np.isfinite(x) or x < 0.0:
        raise ValueError(f"{name} must be a finite number >= 0 in {unit}; got {value!r}")
    return x


def instance_of(obj, cls, name: str) -> None:
    """TypeError naming ``name`` unless ``obj`` is a ``cls``."""
    if not isinstance(obj, cls):
        raise TypeError(f"{name} must be a {cls.__name__}; got {type(obj).__name__}")
