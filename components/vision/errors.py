"""Exceptions of the vision library: one root, ``VisionError``, and specific subclasses."""

from __future__ import annotations


class VisionError(Exception):
    """Root of every error raised by ``components.vision``."""


class InvalidConfig(VisionError, ValueError):
    """A configuration field is out of its valid range."""

    def __init__(self, config: str, field: str, value: object, expected: str) -> None:
        super().__init__(f"{config}.{field} = {value!r}: expected {expected}")
        self.config = config
        self.field = field


class InvalidInput(VisionError, ValueError):
    """An argument (image, intrinsics, corners...) has the wrong type, shape or values."""


class InvalidTagMap(VisionError, ValueError):
    """A tag placement is invalid (duplicate id, bad size, non-rigid transform)."""

    def __init__(self, message: str, tag_id: int | None = None) -> None:
        prefix = f"tag {tag_id}: " if tag_id is not None else ""
        super().__init__(prefix + message)
        self.tag_id = tag_id


class UnknownObject(VisionError, KeyError):
    """An object name that the tag map does not have."""

    def __init__(self, name: str, available: tuple[str, ...]) -> None:
        super().__init__(f"object {name!r} not in tag map; available: {sorted(available)}")
        self.name = name

    def __str__(self) -> str:
        return str(self.args[0])
