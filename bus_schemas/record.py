"""The base of every bus struct: frozen, keyword-only, and strict about unknown fields."""

from __future__ import annotations

import msgspec


class Record(msgspec.Struct, frozen=True, kw_only=True, forbid_unknown_fields=True):
    """Base struct. Float fields must be given floats (an int would encode as an int, and the
    decoded message would then re-encode to different bytes)."""
