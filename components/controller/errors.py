"""The controller's exceptions: one root, `ControllerError`, and a few specific subclasses."""

from __future__ import annotations

from collections.abc import Iterable


class ControllerError(Exception):
    """Root of every error raised by the controller library."""


class InvalidControllerConfig(ControllerError):
    """A configuration value that cannot work (negative gain, wrong shape, unknown kind)."""


class UnknownTaskFrame(ControllerError):
    """A task names a frame that the robot model does not have."""

    def __init__(self, name: str, available: Iterable[str]) -> None:
        super().__init__(f"frame {name!r} not in model; available: {sorted(available)}")
        self.name = name


class UnknownEdgeKind(ControllerError):
    """The synthesis table has no controller for this edge kind."""

    def __init__(self, kind: str, known: Iterable[str]) -> None:
        super().__init__(f"no controller for edge kind {kind!r}; known kinds: {sorted(known)}")
        self.kind = kind


class ShapeMismatch(ControllerError):
    """An input vector or matrix does not have the shape the model needs."""

    def __init__(self, what: str, expected: tuple[int, ...], got: tuple[int, ...]) -> None:
        super().__init__(f"{what}: expected shape {expected}, got {got}")
        self.what = what
