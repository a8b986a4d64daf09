"""Run ids and output folders: a fresh folder under `recordings/` by default."""

from __future__ import annotations

import os
import secrets
from datetime import UTC, datetime
from pathlib import Path

RECORDINGS = Path(os.environ.get("MM_RECORDINGS", "recordings"))


def new_run_id() -> str:
    """A readable, unique run id (wall clock is fine here: it only names the run)."""
    return datetime.now(UTC).strftime("r%Y%m%d-%H%M%S-") + secrets.token_hex(2)


def new_run_dir(out_dir: Path | None = None) -> tuple[str, Path]:
    """(run id, folder); the folder is created, and defaults to ``recordings/<run id>``."""
    run_id = new_run_id()
    out = Path(out_dir) if out_dir is not None else RECORDINGS / run_id
    out.mkdir(parents=True, exist_ok=True)
    return run_id, out
