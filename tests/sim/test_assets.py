"""Generated-asset folders: a killed simulator's folder is removed by the next one."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from sim.assets import PREFIX, new_asset_folder


def test_folders_of_dead_processes_are_removed_and_live_ones_kept(tmp_path: Path) -> None:
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    stale = tmp_path / f"{PREFIX}{int(dead.stdout)}_abc"
    stale.mkdir()
    (stale / "robot.urdf").write_text("<robot/>")
    live = tmp_path / f"{PREFIX}{os.getppid()}_def"  # our parent: alive
    live.mkdir()
    other = tmp_path / "unrelated"
    other.mkdir()
    mine = new_asset_folder(tmp_path)
    assert mine.is_dir() and mine.name.startswith(f"{PREFIX}{os.getpid()}_")
    assert not stale.exists() and live.exists() and other.exists()
