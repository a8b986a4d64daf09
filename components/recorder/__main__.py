"""``python -m components.recorder --run-id ID --out RUN.mcap [--connect EP] [--metadata JSON]``."""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from components.recorder.recorder import Recorder
from components.runtime.bus import BusConfig


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m components.recorder", description=__doc__)
    p.add_argument("--run-id", required=True)
    p.add_argument("--out", required=True, type=Path)
    p.add_argument("--prefix", default="mm")
    p.add_argument("--mode", choices=("peer", "client", "router"), default="peer")
    p.add_argument("--listen", action="append", default=[])
    p.add_argument("--connect", action="append", default=[])
    p.add_argument("--metadata", default="{}", help="JSON object of strings")
    args = p.parse_args(argv)
    logging.basicConfig(level="INFO", format="%(asctime)s recorder %(levelname)s %(message)s")
    metadata = {k: str(v) for k, v in json.loads(args.metadata).items()}
    bus = BusConfig(
        run_id=args.run_id,
        prefix=args.prefix,
        mode=args.mode,
        listen=tuple(args.listen),
        connect=tuple(args.connect),
    )
    return Recorder(bus, args.out, metadata).run()


if __name__ == "__main__":
    sys.exit(main())
