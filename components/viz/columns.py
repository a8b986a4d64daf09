"""Temporal transforms and scalars, buffered per entity and sent as columns.

One `rr.log` of a `Transform3D` costs ≈ 90 µs here, a row of `send_columns` ≈ 1 µs: a run has
tens of thousands of link poses and error samples, so they go out in columns. Rerun indexes
every row by its own time, so the order between columns and single logs does not matter.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import numpy.typing as npt
import pinocchio as pin
import rerun as rr

TIMELINE = "sim_time"


def quaternion_xyzw(R: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """Unit quaternion (x, y, z, w) of a rotation matrix."""
    return np.asarray(pin.Quaternion(np.asarray(R, dtype=np.float64)).coeffs(), dtype=np.float64)


class ColumnBuffer:
    """Per-entity buffers of (sim time, transform) and (sim time, scalar) rows."""

    def __init__(self, stream: rr.RecordingStream, batch_rows: int) -> None:
        self._stream = stream
        self._batch_rows = batch_rows
        self._transforms: defaultdict[str, list[tuple[int, npt.NDArray[np.float64]]]] = defaultdict(
            list
        )
        self._scalars: defaultdict[str, list[tuple[int, float]]] = defaultdict(list)

    def transform(self, entity: str, stamp_ns: int, T: npt.NDArray[np.float64]) -> None:
        """Pose of `entity` in its parent at `stamp_ns` (4x4 homogeneous)."""
        rows = self._transforms[entity]
        rows.append((stamp_ns, np.asarray(T, dtype=np.float64)))
        if len(rows) >= self._batch_rows:
            self._flush_transforms(entity)

    def scalar(self, entity: str, stamp_ns: int, value: float) -> None:
        """One sample of a time series."""
        rows = self._scalars[entity]
        rows.append((stamp_ns, float(value)))
        if len(rows) >= self._batch_rows:
            self._flush_scalars(entity)

    def flush(self) -> None:
        """Send every buffered row."""
        for entity in list(self._transforms):
            self._flush_transforms(entity)
        for entity in list(self._scalars):
            self._flush_scalars(entity)

    def _time_column(self, stamps: list[int]) -> rr.TimeColumn:
        return rr.TimeColumn(TIMELINE, duration=np.asarray(stamps, dtype="timedelta64[ns]"))

    def _flush_transforms(self, entity: str) -> None:
        rows = self._transforms.pop(entity, [])
        if not rows:
            return
        Ts = np.stack([T for _, T in rows])
        self._stream.send_columns(
            entity,
            indexes=[self._time_column([t for t, _ in rows])],
            columns=rr.Transform3D.columns(
                translation=Ts[:, :3, 3],
                quaternion=np.stack([quaternion_xyzw(T[:3, :3]) for T in Ts]),
            ),
        )

    def _flush_scalars(self, entity: str) -> None:
        rows = self._scalars.pop(entity, [])
        if not rows:
            return
        self._stream.send_columns(
            entity,
            indexes=[self._time_column([t for t, _ in rows])],
            columns=rr.Scalars.columns(scalars=np.array([v for _, v in rows])),
        )
