"""``python -m orchestrator replay RUN.mcap --swap COMPONENT``: replay one component against a
recording and say whether (and where) it differs. See `components.runtime.replay`."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from components.runtime.replay import ReplayOptions, replay_recording
from components.runtime.replay_config import ReplayError
from components.runtime.replay_report import EXIT_ERROR, format_report


def replay_command(
    recording: Path,
    swap: str,
    out: Path | None = None,
    sets: Sequence[str] = (),
    atol: float = 0.0,
    live: bool = False,
    until_s: float | None = None,
) -> int:
    """Replay `swap` against `recording`, print the report, return the exit code.

    Returns:
        0 identical (within `atol`); 1 differs; 2 cannot replay (the message says why);
        3 identical as far as a truncated recording goes.
    """
    until_ns = None if until_s is None else round(until_s * 1e9)
    options = ReplayOptions(sets=tuple(sets), atol=atol, out=out, live=live, until_ns=until_ns)
    try:
        report = replay_recording(Path(recording), swap, options)
    except ReplayError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    print(format_report(report))
    return report.exit_code


def add_replay_parser(sub: object) -> None:
    """Add the ``replay`` subcommand to the orchestrator's subparsers."""
    p = sub.add_parser(  # type: ignore[attr-defined]
        "replay", help="replay one component against a recording and compare its outputs"
    )
    p.add_argument("recording", type=Path)
    p.add_argument("--swap", required=True, help="process name of the component to re-run")
    p.add_argument("--out", type=Path, default=None, help="write the replayed recording here")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                   help="override a config value (JSON, dotted keys)")  # fmt: skip
    p.add_argument("--atol", type=float, default=0.0, help="absolute tolerance for floats")
    p.add_argument("--live", action="store_true", help="run the component as a real process")
    p.add_argument("--until", dest="until_s", type=float, default=None, metavar="SECONDS",
                   help="replay only the ticks up to this simulation time")  # fmt: skip
