"""Where the robot descriptions of the `example-robot-data` package live."""

from __future__ import annotations

import functools
import importlib.metadata
from pathlib import Path


class RobotModelError(Exception):
    """Root of the robot-model errors: a description that cannot be found or built."""


@functools.cache
def robots_dir() -> Path:
    """The `robots/` folder of the installed `example-robot-data` distribution.

    Raises:
        RobotModelError: If the package is not installed.
    """
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as exc:
        raise RobotModelError("the example-robot-data package is not installed") from exc
    path = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    if not path.is_dir():
        raise RobotModelError(f"example-robot-data is installed but has no robots folder at {path}")
    return path


def package_root() -> Path:
    """The folder that `package://example-robot-data/...` URIs are relative to."""
    return robots_dir().parent.parent


def description_file(relative: str) -> Path:
    """A file of the package, e.g. ``tiago_description/robots/tiago.urdf``.

    Raises:
        RobotModelError: If the file does not exist.
    """
    path = robots_dir() / relative
    if not path.is_file():
        raise RobotModelError(f"no robot description {relative!r} in {robots_dir()}")
    return path
