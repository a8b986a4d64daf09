"""The one error type of the scenario library."""

from __future__ import annotations


class ScenarioError(Exception):
    """A scenario file that cannot be read or does not validate.

    Attributes:
        file: The scenario file (as given to `load_scenario`).
        field: Dotted path of the offending field, e.g. ``part.holes[2].diameter_m``
            (empty when the whole file is at fault).
        expected: What the field should be.
    """

    def __init__(self, file: str, field: str, expected: str) -> None:
        where = f"{file}: {field}" if field else file
        super().__init__(f"{where}: {expected}")
        self.file = file
        self.field = field
        self.expected = expected
