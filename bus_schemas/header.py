"""The header every message carries, and references to messages (for step traces)."""

from __future__ import annotations

from bus_schemas.record import Record


class Header(Record, frozen=True):
    """Where a message comes from and the simulation time it refers to.

    Attributes:
        stamp_ns: Time of validity on the run's clock (simulation time), never wall time.
        seq: Per-(source, key) counter from 0; a gap means a lost message.
        source: Process name from the launch graph, e.g. ``controller``.
    """

    stamp_ns: int
    seq: int
    source: str


class MsgRef(Record, frozen=True):
    """A message identified by its key (relative to the run) and its sequence number."""

    key: str
    seq: int
