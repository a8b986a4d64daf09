"""Temporary folders for the files a world generates (URDF copy, tag meshes).

A world removes its folder when closed; a simulator killed with SIGKILL cannot. So each folder
is named after the process that made it, and making one first removes the folders of
processes that no longer exist.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

PREFIX = "sim_assets_"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process: alive
        return True
    return True


def remove_stale_asset_folders(root: Path | None = None) -> list[Path]:
    """Remove the asset folders of dead processes under `root` (the temp dir); the removed."""
    removed = []
    for folder in Path(root or tempfile.gettempdir()).glob(f"{PREFIX}*_*"):
        pid_text = folder.name[len(PREFIX) :].split("_", 1)[0]
        if folder.is_dir() and pid_text.isdigit() and not _alive(int(pid_text)):
            shutil.rmtree(folder, ignore_errors=True)
            removed.append(folder)
    return removed


def new_asset_folder(root: Path | None = None) -> Path:
    """A fresh folder for this process's generated assets (stale ones removed first)."""
    remove_stale_asset_folders(root)
    return Path(tempfile.mkdtemp(prefix=f"{PREFIX}{os.getpid()}_", dir=root))
