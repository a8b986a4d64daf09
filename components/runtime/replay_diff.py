"""Where two encoded messages differ: the first field path, with both values.

Both payloads are decoded with the reference ``msgpack`` package (any client can read the bus)
and walked together. Floats are equal within ``atol``; numpy arrays on the bus (maps with
``dtype``, ``shape`` and ``data``) are compared element-wise, also within ``atol``.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple, cast

import msgpack  # pyright: ignore[reportMissingTypeStubs]  # msgpack ships no type information
import numpy as np

_MISSING = object()


class FieldDiff(NamedTuple):
    """The first difference: a field path like ``velocities_rad_s[0]`` and both values."""

    path: str
    recorded: Any
    new: Any


def _unpack(payload: bytes) -> Any:
    try:
        # msgpack ships no types: unpackb is Unknown to pyright
        return msgpack.unpackb(payload, raw=False, strict_map_key=False)  # pyright: ignore[reportUnknownMemberType, reportUnknownVariableType]
    except (ValueError, msgpack.UnpackException, UnicodeDecodeError) as exc:
        return f"<not msgpack: {exc}>"


def first_difference(recorded: bytes, new: bytes, atol: float = 0.0) -> FieldDiff | None:
    """The first differing field of two payloads, or None if equal (within `atol`)."""
    if recorded == new:
        return None
    return _walk(_unpack(recorded), _unpack(new), "", atol)


def _join(path: str, key: Any) -> str:
    return f"{path}.{key}" if path else str(key)


def _is_array(value: Any) -> bool:
    if not isinstance(value, dict):
        return False
    return set(cast("dict[Any, Any]", value)) == {"dtype", "shape", "data"}


def _walk(a: Any, b: Any, path: str, atol: float) -> FieldDiff | None:
    if _is_array(a) and _is_array(b):
        return _walk_array(a, b, path, atol)
    # msgpack decodes maps and arrays to dict and list of anything
    if isinstance(a, dict) and isinstance(b, dict):
        return _walk_map(cast("dict[Any, Any]", a), cast("dict[Any, Any]", b), path, atol)
    if isinstance(a, list) and isinstance(b, list):
        return _walk_list(cast("list[Any]", a), cast("list[Any]", b), path, atol)
    if _equal_scalars(a, b, atol):
        return None
    return FieldDiff(path or "(message)", _shown(a), _shown(b))


def _walk_map(a: dict[Any, Any], b: dict[Any, Any], path: str, atol: float) -> FieldDiff | None:
    for key in [*a, *(k for k in b if k not in a)]:
        diff = _walk(a.get(key, _MISSING), b.get(key, _MISSING), _join(path, key), atol)
        if diff is not None:
            return diff
    return None


def _walk_list(a: list[Any], b: list[Any], path: str, atol: float) -> FieldDiff | None:
    for i in range(max(len(a), len(b))):
        x = a[i] if i < len(a) else _MISSING
        y = b[i] if i < len(b) else _MISSING
        diff = _walk(x, y, f"{path}[{i}]", atol)
        if diff is not None:
            return diff
    return None


def _equal_scalars(a: Any, b: Any, atol: float) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        if math.isnan(a) and math.isnan(b):
            return True
        return a == b or abs(a - b) <= atol
    return type(a) is type(b) and a == b


def _walk_array(a: dict[str, Any], b: dict[str, Any], path: str, atol: float) -> FieldDiff | None:
    for key in ("dtype", "shape"):
        if a[key] != b[key]:
            return FieldDiff(_join(path, key), a[key], b[key])
    if a["data"] == b["data"]:
        return None
    try:
        x = np.frombuffer(a["data"], dtype=np.dtype(a["dtype"])).reshape(a["shape"])
        y = np.frombuffer(b["data"], dtype=np.dtype(b["dtype"])).reshape(b["shape"])
    except (TypeError, ValueError):
        return FieldDiff(_join(path, "data"), _shown(a["data"]), _shown(b["data"]))
    tol = atol if x.dtype.kind == "f" else 0.0
    close = np.isclose(x, y, rtol=0.0, atol=tol, equal_nan=True) if x.size else np.ones(0, bool)
    if bool(np.all(close)):
        return None
    index = np.unravel_index(int(np.argmin(close.ravel())), x.shape) if x.shape else ()
    where = ",".join(str(int(i)) for i in index)
    return FieldDiff(f"{path}[{where}]", x[index].item(), y[index].item())


def _shown(value: Any) -> Any:
    if value is _MISSING:
        return "(absent)"
    if isinstance(value, bytes) and len(value) > 32:
        return f"<{len(value)} bytes: {value[:16].hex()}...>"
    return value
