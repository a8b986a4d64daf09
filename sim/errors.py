"""The one error type of the simulator."""

from __future__ import annotations


class SimError(Exception):
    """The simulator cannot build or run a scene (bad scenario content, missing frame, ...)."""
