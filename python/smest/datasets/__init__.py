"""Readers of public robotics datasets (the data are never shipped with smest)."""

from . import mrclam

__all__ = ["mrclam"]
