"""Make the golden recordings that `tests/replay/test_golden_runs.py` replays.

    .venv/bin/python scripts/make_golden_recordings.py [--seconds 1.0]

Each golden recording is a real run (real processes on Zenoh, recorded by the recorder) of a
small launch graph, kept small (<= 1 MB). After writing it, every component is replayed
in-process and must come out identical.
"""

from __future__ import annotations

import argparse
import secrets
import shutil
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from components.recorder.reader import McapLog  # noqa: E402
from components.runtime.replay import ReplayOptions, replay_recording  # noqa: E402
from components.runtime.replay_config import parse_run_record  # noqa: E402
from components.runtime.replay_report import format_report  # noqa: E402
from orchestrator.graph import DEMO_GRAPH, load_graph  # noqa: E402
from orchestrator.launcher import Launcher, RunPlan  # noqa: E402

GOLDEN = ROOT / "tests" / "golden"
MAX_BYTES = 1_000_000


def make_demo(seconds: float, seed: int) -> Path:
    """Record the demo graph (one-joint sim + P controller) into tests/golden/demo.mcap."""
    with tempfile.TemporaryDirectory(prefix="golden-") as tmp:
        plan = RunPlan(
            graph=load_graph(DEMO_GRAPH),
            run_id=f"golden{secrets.token_hex(3)}",
            out_dir=Path(tmp),
            seed=seed,
            until_ns=int(seconds * 1e9),
            metadata={"graph": DEMO_GRAPH.name, "golden": "demo",
                      "command": "scripts/make_golden_recordings.py"},
        )  # fmt: skip
        with Launcher(plan) as launcher:
            codes = launcher.wait_exit(plan.graph.names(), timeout_s=120)
        if any(code != 0 for code in codes.values()):
            raise SystemExit(f"demo run failed: exit codes {codes}")
        GOLDEN.mkdir(parents=True, exist_ok=True)
        out = GOLDEN / "demo.mcap"
        shutil.copyfile(launcher.recording, out)
    return out


def check(path: Path) -> None:
    """Size bound and an identical in-process replay of every re-runnable component."""
    size = path.stat().st_size
    if size > MAX_BYTES:
        raise SystemExit(f"{path}: {size} bytes, more than the {MAX_BYTES} allowed")
    run = parse_run_record(McapLog(path).run_metadata(), str(path))
    for name, entry in sorted(run.processes.items()):
        if entry.replay != "rerun":
            continue
        report = replay_recording(path, name, ReplayOptions())
        print(format_report(report))
        if report.exit_code != 0:
            raise SystemExit(f"{path}: replay of {name} is not identical")
    print(f"{path}: {size} bytes, ok")


def main() -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    p.add_argument("--seconds", type=float, default=1.0)
    p.add_argument("--seed", type=int, default=7)
    args = p.parse_args()
    check(make_demo(args.seconds, args.seed))
    return 0


if __name__ == "__main__":
    sys.exit(main())
