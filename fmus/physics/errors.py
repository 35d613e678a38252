"""Errors of the physics: a state outside the range where a model equation is defined."""

from __future__ import annotations

import math


class ModelRangeError(ArithmeticError):
    """A model equation is singular or undefined at the current state (e.g. the turbine's
    flow-head coefficient at zero, the oil film or the seal at their clearance)."""


def check_positive(name: str, value: float, unit: str) -> None:
    """``ValueError`` ``NAME must be > 0 UNIT, got VALUE`` unless ``value`` is finite and > 0
    (a parameter of the elastic penstock or the waterway; the C kernel's hc_positive)."""
    if not (value > 0.0 and math.isfinite(value)):
        raise ValueError(f"{name} must be > 0 {unit}, got {value}")


def check_non_negative(name: str, value: float, unit: str) -> None:
    """``ValueError`` ``NAME must be >= 0 UNIT, got VALUE`` unless ``value`` is finite and
    >= 0 (the C kernel's hc_non_negative)."""
    if not (value >= 0.0 and math.isfinite(value)):
        raise ValueError(f"{name} must be >= 0 {unit}, got {value}")
