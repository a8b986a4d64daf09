"""What an ``.rrd`` file holds, per entity, read back with Rerun's own reader."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
from rerun.chunk import RrdReader

from components.viz.columns import TIMELINE


@dataclass
class EntitySummary:
    """Rows of one entity: static ones, temporal ones and their sim-time range (ns).

    Attributes:
        static_rows: Rows logged statically.
        rows: Rows on the ``sim_time`` timeline.
        t_min_ns, t_max_ns: Their time range (-1 when there are none).
        components: Component names seen, e.g. ``Transform3D:translation``.
    """

    static_rows: int = 0
    rows: int = 0
    t_min_ns: int = -1
    t_max_ns: int = -1
    components: frozenset[str] = frozenset()


def _times_ns(column: pa.Array) -> np.ndarray:
    return np.asarray(column.cast(pa.int64()).to_numpy(zero_copy_only=False), dtype=np.int64)


def summarise_rrd(path: Path) -> dict[str, EntitySummary]:
    """Entity path (without the leading ``/``) -> its summary, for the file's first recording."""
    out: dict[str, EntitySummary] = {}
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        entity = batch.schema.metadata[b"rerun:entity_path"].decode().lstrip("/")
        summary = out.setdefault(entity, EntitySummary())
        names = set(batch.schema.names)
        data = {n for n in names if ":" in n}
        summary.components = summary.components | data
        if TIMELINE not in names:
            summary.static_rows += batch.num_rows
            continue
        times = _times_ns(batch.column(TIMELINE))
        summary.rows += len(times)
        if len(times):
            lo, hi = int(times.min()), int(times.max())
            summary.t_min_ns = lo if summary.t_min_ns < 0 else min(lo, summary.t_min_ns)
            summary.t_max_ns = max(hi, summary.t_max_ns)
    return out
