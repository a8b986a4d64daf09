"""``python -m orchestrator view RUN.mcap [--save RUN.rrd] [--no-images] [--image-every N]``."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from components.viz import SinkOptions, VizError, from_recording


def add_view_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the ``view`` subcommand to the orchestrator's command line."""
    p = sub.add_parser("view", help="show a recording in Rerun, or save it as .rrd")
    p.add_argument("recording", type=Path, help="the run's MCAP file")
    p.add_argument("--save", type=Path, default=None, help="write RUN.rrd instead of showing")
    p.add_argument("--no-images", action="store_true", help="leave the camera pixels out")
    p.add_argument("--image-every", type=int, default=1, metavar="N", help="every Nth image")
    p.add_argument("--scenario", type=Path, default=None, help="override the run's scenario")


def has_display() -> bool:
    """Whether a viewer window can open here (X11 or Wayland)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def view_command(
    recording: Path, save: Path | None, options: SinkOptions, scenario: Path | None = None
) -> int:
    """Convert a recording to ``.rrd`` (`save`) or stream it to a spawned viewer.

    Returns:
        The exit code: 0 done, 2 bad recording or options, 3 no display to show on.
    """
    if save is None and not has_display():
        print(f"error: no display to open the Rerun viewer on (DISPLAY is not set); save the "
              f"recording instead: view {recording} --save {recording.with_suffix('.rrd')}, "
              f"then open it with `rerun FILE.rrd` where there is a display",
              file=sys.stderr)  # fmt: skip
        return 3
    try:
        stats = from_recording(recording, options, save=save, spawn=save is None,
                               scenario=scenario)  # fmt: skip
    except (VizError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    shown = sum(stats.counts.values())
    where = f"saved {save} ({save.stat().st_size / 1e6:.1f} MB)" if save else "sent to the viewer"
    print(f"{recording}: {shown} messages in {stats.seconds:.1f} s, {where}"
          + (f"; {stats.rejected} undecodable" if stats.rejected else "")
          + ("" if stats.scenario else "; no scenario found: robot only"))  # fmt: skip
    return 0


def run_view(args: argparse.Namespace) -> int:
    """The ``view`` subcommand from parsed arguments."""
    try:
        options = SinkOptions(images=not args.no_images, image_every=args.image_every)
    except VizError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return view_command(args.recording, args.save, options, args.scenario)
