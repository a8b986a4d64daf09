"""The optional SAPIEN viewer window: for a person to watch a run; it never changes outputs."""

from __future__ import annotations

import os
from typing import Any

import sapien

from sim.errors import SimError


def display_available() -> bool:
    """Whether an X11 or Wayland display is set for this process."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


class SceneViewer:
    """A SAPIEN viewer window on a scene, redrawn every `every` ticks."""

    def __init__(
        self, scene: sapien.Scene, every: int = 4, resolution: tuple[int, int] = (960, 540)
    ) -> None:
        """Open the window.

        Args:
            scene: The scene to show.
            every: Redraw every this many ticks.
            resolution: Window size in pixels (SAPIEN's default 1920x1080 takes seconds per
                redraw on the CPU renderer).

        Raises:
            SimError: If there is no display (DISPLAY / WAYLAND_DISPLAY unset) or the
                window cannot be opened.
        """
        if not display_available():
            raise SimError(
                "--viewer needs a display (DISPLAY or WAYLAND_DISPLAY is not set); "
                "run without --viewer, or use `python -m sim snapshot` for a picture"
            )
        from sapien.utils import Viewer

        try:
            self._viewer: Any = Viewer(resolutions=resolution)
            self._viewer.set_scene(scene)
        except Exception as exc:
            raise SimError(f"cannot open the SAPIEN viewer: {exc}") from exc
        self._scene, self._every, self._count = scene, max(1, every), 0
        self.redraws = 0

    def tick(self) -> None:
        """Redraw (every `every` calls); closing the window only stops the redraws."""
        self._count += 1
        if self._viewer is None or self._count % self._every:
            return
        if self._viewer.closed:
            self._viewer = None
            return
        self._scene.update_render()
        self._viewer.render()
        self.redraws += 1
