"""Golden samples: one encoded sample per schema version, with its readable JSON.

A test decodes every ``.bin`` and compares it with the ``.json``, so a schema edit that breaks
old recordings fails in CI (STYLE §5.5). Regenerate only deliberately: ``make golden``.
"""

from __future__ import annotations

from pathlib import Path

import msgspec

from bus_schemas.codec import encode
from bus_schemas.messages import Message
from bus_schemas.samples import SAMPLES

GOLDEN_DIR = Path(__file__).parent / "golden"


def golden_stem(tag: str) -> str:
    """File stem of a tag: ``control.JointState/1`` -> ``control.JointState-1``."""
    return tag.replace("/", "-")


def golden_paths(tag: str) -> tuple[Path, Path]:
    """The (.bin, .json) golden files of a tag."""
    stem = golden_stem(tag)
    return GOLDEN_DIR / f"{stem}.bin", GOLDEN_DIR / f"{stem}.json"


def to_json(message: Message) -> bytes:
    """Readable, stable JSON of a message (bytes fields as base64)."""
    return msgspec.json.format(msgspec.json.encode(message, order="sorted"), indent=2) + b"\n"


def write_golden() -> list[Path]:
    """Write every sample; returns the paths written."""
    GOLDEN_DIR.mkdir(exist_ok=True)
    written: list[Path] = []
    for tag, make in sorted(SAMPLES.items()):
        message = make()
        bin_path, json_path = golden_paths(tag)
        bin_path.write_bytes(encode(message))
        json_path.write_bytes(to_json(message))
        written += [bin_path, json_path]
    return written
