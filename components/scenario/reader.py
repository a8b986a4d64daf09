"""A validating reader over a parsed TOML table that tracks the dotted path of each field.

Every accessor checks type and range and records the key as used; `finish()` rejects keys
that were never read, so a misspelt field is an error, not a silently ignored default.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from typing import Any

from components.scenario.errors import ScenarioError

_MISSING: Any = object()


class TableReader:
    """Reads one TOML table; errors name the file and the field path."""

    def __init__(self, table: Mapping[str, Any], file: str, path: str = "") -> None:
        self._table = table
        self._file = file
        self._path = path
        self._used: set[str] = set()

    def field_path(self, key: str) -> str:
        return f"{self._path}.{key}" if self._path else key

    def error(self, key: str, expected: str) -> ScenarioError:
        return ScenarioError(self._file, self.field_path(key) if key else self._path, expected)

    def has(self, key: str) -> bool:
        return key in self._table

    def _get(self, key: str, default: Any) -> Any:
        self._used.add(key)
        if key in self._table:
            return self._table[key]
        if default is _MISSING:
            raise self.error(key, "missing required field")
        return default

    def string(self, key: str, default: Any = _MISSING) -> str:
        value = self._get(key, default)
        if not isinstance(value, str):
            raise self.error(key, f"expected a string, got {value!r}")
        return value

    def boolean(self, key: str, default: Any = _MISSING) -> bool:
        value = self._get(key, default)
        if not isinstance(value, bool):
            raise self.error(key, f"expected true or false, got {value!r}")
        return value

    def integer(self, key: str, default: Any = _MISSING, *, minimum: int | None = None) -> int:
        value = self._get(key, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(key, f"expected an integer, got {value!r}")
        if minimum is not None and value < minimum:
            raise self.error(key, f"expected an integer >= {minimum}, got {value}")
        return value

    def number(
        self,
        key: str,
        default: Any = _MISSING,
        *,
        minimum: float | None = None,
        maximum: float | None = None,
        positive: bool = False,
    ) -> float:
        value = self._get(key, default)
        return self._check_number(key, value, minimum, maximum, positive)

    def _check_number(
        self, key: str, value: Any, minimum: float | None, maximum: float | None, positive: bool
    ) -> float:
        if (
            isinstance(value, bool)
            or not isinstance(value, int | float)
            or not math.isfinite(value)
        ):
            raise self.error(key, f"expected a finite number, got {value!r}")
        value = float(value)
        if positive and value <= 0.0:
            raise self.error(key, f"expected a number > 0, got {value}")
        if minimum is not None and value < minimum:
            raise self.error(key, f"expected a number >= {minimum}, got {value}")
        if maximum is not None and value > maximum:
            raise self.error(key, f"expected a number <= {maximum}, got {value}")
        return value

    def vector(
        self, key: str, size: int, default: Any = _MISSING, *, positive: bool = False
    ) -> tuple[float, ...]:
        value = self._get(key, default)
        if not isinstance(value, list | tuple) or len(value) != size:
            raise self.error(key, f"expected an array of {size} numbers, got {value!r}")
        return tuple(
            self._check_number(f"{key}[{i}]", v, None, None, positive) for i, v in enumerate(value)
        )

    def table(self, key: str, default: Any = _MISSING) -> TableReader:
        value = self._get(key, {} if default is not _MISSING else _MISSING)
        if not isinstance(value, Mapping):
            raise self.error(key, f"expected a table, got {value!r}")
        return TableReader(value, self._file, self.field_path(key))

    def tables(self, key: str, *, min_count: int = 0) -> Iterator[TableReader]:
        value = self._get(key, [])
        if not isinstance(value, list) or not all(isinstance(v, Mapping) for v in value):
            raise self.error(key, "expected an array of tables ([[...]])")
        if len(value) < min_count:
            raise self.error(key, f"expected at least {min_count} entries, got {len(value)}")
        for i, item in enumerate(value):
            yield TableReader(item, self._file, f"{self.field_path(key)}[{i}]")

    def keys(self) -> list[str]:
        """All keys of the table (marks them used: the caller validates each)."""
        self._used.update(self._table)
        return list(self._table)

    def finish(self) -> None:
        """Raise if the table holds a key that no accessor read."""
        unknown = sorted(set(self._table) - self._used)
        if unknown:
            raise self.error(unknown[0], f"unknown field (known here: {sorted(self._used)})")
