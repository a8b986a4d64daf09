"""``python -m bus_schemas``: list every schema with its version and topics; golden samples.

Usage:
    python -m bus_schemas                 list schemas, versions and topics
    python -m bus_schemas schema TAG      print a schema's JSON Schema
    python -m bus_schemas golden --write  regenerate bus_schemas/golden/ (review the diff!)
"""

from __future__ import annotations

import argparse
import sys

from bus_schemas.golden_files import write_golden
from bus_schemas.messages import MESSAGE_TYPES
from bus_schemas.schema_export import json_schema
from bus_schemas.topics import COMMON_TOPICS, TOPICS


def _list() -> None:
    topics: dict[str, list[str]] = {}
    for topic, types in TOPICS.items():
        for t in types:
            topics.setdefault(t.__struct_config__.tag, []).append(topic)  # type: ignore[arg-type]
    for noun, types in COMMON_TOPICS.items():
        for t in types:
            topics.setdefault(t.__struct_config__.tag, []).append(f"<component>/{noun}")  # type: ignore[arg-type]
    print(f"{'schema':34} {'version':>7}  key (under <prefix>/<run_id>/)")
    for tag in sorted(MESSAGE_TYPES):
        name, _, version = tag.rpartition("/")
        print(f"{name:34} {version:>7}  {', '.join(topics.get(tag, ['(payload only)']))}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m bus_schemas", description=(__doc__ or "").split("\n")[0]
    )
    sub = parser.add_subparsers(dest="command")
    schema = sub.add_parser("schema", help="print the JSON Schema of a tag")
    schema.add_argument("tag")
    golden = sub.add_parser("golden", help="golden samples")
    golden.add_argument("--write", action="store_true", help="regenerate the golden files")
    args = parser.parse_args(argv)
    if args.command == "schema":
        if args.tag not in MESSAGE_TYPES:
            print(f"unknown schema {args.tag!r}; known: {sorted(MESSAGE_TYPES)}", file=sys.stderr)
            return 2
        print(json_schema(args.tag).decode())
    elif args.command == "golden":
        if not args.write:
            parser.error("golden needs --write (the check is a test: tests/schemas)")
        for path in write_golden():
            print(path)
    else:
        _list()
    return 0


if __name__ == "__main__":
    sys.exit(main())
