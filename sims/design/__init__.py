"""Designs: pure functions from parameters to gains and facts."""

from .result import Design

__all__ = ["Design"]
