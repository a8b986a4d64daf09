"""Numpy arrays on the bus: (dtype, shape, little-endian bytes), readable by any msgpack client."""

from __future__ import annotations

from typing import Any, Final

import numpy as np
import numpy.typing as npt

from bus_schemas.record import Record

ALLOWED_DTYPES: Final = frozenset(
    {"<f8", "<f4", "<i8", "<i4", "<i2", "<u8", "<u4", "<u2", "|u1", "|i1", "|b1"}
)


class NDArray(Record, frozen=True):
    """A dense array.

    Attributes:
        dtype: Numpy dtype string with explicit little-endian byte order (``<f8``, ``|u1``...).
        shape: Array shape.
        data: The C-ordered element bytes.
    """

    dtype: str
    shape: tuple[int, ...]
    data: bytes

    def __post_init__(self) -> None:
        if self.dtype not in ALLOWED_DTYPES:
            raise ValueError(
                f"dtype {self.dtype!r} not allowed; expected one of {sorted(ALLOWED_DTYPES)}"
            )
        n = int(np.prod(self.shape, dtype=np.int64)) if self.shape else 1
        if n * np.dtype(self.dtype).itemsize != len(self.data):
            raise ValueError(
                f"array of shape {self.shape} and dtype {self.dtype} needs "
                f"{n * np.dtype(self.dtype).itemsize} bytes, got {len(self.data)}"
            )

    def to_numpy(self) -> npt.NDArray[Any]:
        """A read-only view of the array (no copy); its dtype is the payload's."""
        return np.frombuffer(self.data, dtype=np.dtype(self.dtype)).reshape(self.shape)


def from_numpy(array: npt.ArrayLike, dtype: npt.DTypeLike | None = None) -> NDArray:
    """Wrap an array for the bus, converting to little-endian C order."""
    arr = np.asarray(array, dtype=dtype)
    arr = np.ascontiguousarray(arr, dtype=arr.dtype.newbyteorder("<"))
    return NDArray(dtype=arr.dtype.str, shape=tuple(int(s) for s in arr.shape), data=arr.tobytes())
