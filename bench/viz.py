"""Viewer conversion benchmark: seconds and .rrd size for a run, with and without images.

Usage: ``python bench/viz.py [--recording RUN.mcap] [--repeats N]``, e.g. on a real run made by
``python -m orchestrator launch scenarios/deburring.toml --out DIR``: ``--recording
DIR/run.mcap``. Without a recording, a synthetic one of realistic length is written first (60 s,
200 Hz joint states/truth/errors/FSM, 10 Hz 640x480 images). Prints the median of N
conversions per setting (the machine is shared: noisy).
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from components.viz import SinkOptions, from_recording
from components.viz.synthetic import SyntheticRun, write_synthetic_recording

SCENARIO = Path(__file__).parents[1] / "scenarios" / "deburring.toml"
SETTINGS = {
    "images (jpeg 75, every image)": SinkOptions(),
    "images every 5th (jpeg 75)": SinkOptions(image_every=5),
    "no images": SinkOptions(images=False),
}


def main() -> None:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n")[0])
    p.add_argument("--recording", type=Path, default=None, help="a run's MCAP file")
    p.add_argument("--repeats", type=int, default=3)
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        recording = args.recording
        if recording is None:
            recording = Path(tmp) / "synthetic.mcap"
            t = time.perf_counter()
            run = SyntheticRun(duration_s=60.0, width_px=640, height_px=480)
            counts = write_synthetic_recording(SCENARIO, recording, run)
            print(f"synthetic recording: {sum(counts.values())} messages, "
                  f"{recording.stat().st_size / 1e6:.1f} MB, written in "
                  f"{time.perf_counter() - t:.1f} s")  # fmt: skip
        print(f"{recording.name}: {recording.stat().st_size / 1e6:.0f} MB")
        for name, options in SETTINGS.items():
            seconds, size = [], 0
            for i in range(args.repeats):
                out = Path(tmp) / f"out{i}.rrd"
                t = time.perf_counter()
                from_recording(recording, options, save=out)
                seconds.append(time.perf_counter() - t)
                size = out.stat().st_size
            median = statistics.median(seconds)
            spread = f"(min {min(seconds):.2f}, n={args.repeats})"
            print(f"{name:32s} median {median:6.2f} s {spread}, rrd {size / 1e6:7.1f} MB")


if __name__ == "__main__":
    main()
