"""The optional SAPIEN viewer window (`python -m sim ... --viewer`): a clear error without a
display; on a display (a virtual one, Xvfb) it opens, redraws, and changes no output."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from sim.errors import SimError
from sim.viewer import SceneViewer

pytestmark = pytest.mark.sim
ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios" / "deburring.toml"


def test_without_a_display_the_viewer_is_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(SimError, match="--viewer needs a display"):
        SceneViewer(scene=None)  # type: ignore[arg-type]  # refused before the scene is used
    cli = subprocess.run(
        [sys.executable, "-m", "sim", str(SCENARIO), "--run-id", "x", "--viewer"],
        capture_output=True, text=True, env={k: v for k, v in os.environ.items()
                                             if k not in ("DISPLAY", "WAYLAND_DISPLAY")},
        timeout=120,
    )  # fmt: skip
    assert cli.returncode != 0 and "--viewer needs a display" in cli.stderr


def _free_display() -> int:
    for n in range(90, 200):
        if not Path(f"/tmp/.X11-unix/X{n}").exists() and not Path(f"/tmp/.X{n}-lock").exists():
            return n
    raise RuntimeError("no free X display number in 90..199")


def test_on_a_display_the_viewer_opens_and_changes_no_output() -> None:
    xvfb = shutil.which("Xvfb")
    assert xvfb is not None, "Xvfb is missing: `make setup` installs it (scripts/setup_system.sh)"
    display = _free_display()
    with tempfile.TemporaryFile() as xlog:
        server = subprocess.Popen(
            [xvfb, f":{display}", "-screen", "0", "640x480x24", "-nolisten", "tcp",
             "-displayfd", "1"],
            stdout=subprocess.PIPE, stderr=xlog,
        )  # fmt: skip
        try:
            # -displayfd: Xvfb writes the display number once it accepts clients.
            assert server.stdout is not None
            assert server.stdout.readline().strip() == str(display).encode()
            env = {**os.environ, "DISPLAY": f":{display}"}
            env.pop("WAYLAND_DISPLAY", None)
            probe = subprocess.run(
                [sys.executable, str(ROOT / "tests" / "sim" / "viewer_probe.py"), str(SCENARIO)],
                capture_output=True, text=True, env=env, timeout=600,
            )  # fmt: skip
        finally:
            server.terminate()
            server.wait(timeout=30)
    assert probe.returncode == 0, probe.stderr[-2000:]
    result = json.loads(probe.stdout.strip().splitlines()[-1])
    assert result["redraws"] == 10  # 40 ticks, a redraw every 4th
    assert result["with_viewer"] == result["without"]
