"""Errors of the physics: a state outside the range where a model equation is defined."""

from __future__ import annotations


class ModelRangeError(ArithmeticError):
    """A model equation is singular or undefined at the current state (e.g. the turbine's
    flow-head coefficient at zero, the oil film or the seal at their clearance)."""
