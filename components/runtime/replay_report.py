"""The result of a replay and its human-readable form.

Exit codes: 0 identical (within atol) over a complete recording; 1 the replay differs;
2 the replay could not run (bad recording, unknown component, bad override); 3 identical as
far as the recording goes, but it is truncated or lacks inputs of its last steps.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from components.runtime.replay_compare import Comparison

EXIT_IDENTICAL = 0
EXIT_DIFFERS = 1
EXIT_ERROR = 2
EXIT_INCOMPLETE = 3


@dataclass
class ReplayReport:
    """What a replay found.

    Attributes:
        recording: The recording replayed.
        name: The swapped component's process name.
        component: Its ``package.module:ClassName``.
        mode: ``in-process`` or ``live``.
        steps: Steps replayed.
        traces: Step traces the recording holds for the component.
        comparison: Per-key counts and the first divergence.
        truncation: Why the recording ends early ("" if it is complete).
        stalled: Why the replay stopped before the last recorded step ("" if it did not).
        out: The new recording, if one was written.
        notes: Anything else worth saying (e.g. a component marked ``substitute``).
        wall_s: Wall time of the replay pass (s).
        until_ns: The replay's requested end (sim time, ns), None for the whole recording.
    """

    recording: Path
    name: str
    component: str
    mode: str
    steps: int
    traces: int
    comparison: Comparison
    truncation: str = ""
    stalled: str = ""
    out: Path | None = None
    notes: tuple[str, ...] = ()
    wall_s: float = 0.0
    until_ns: int | None = None

    @property
    def identical(self) -> bool:
        return self.comparison.is_identical

    @property
    def exit_code(self) -> int:
        if not self.identical:
            return EXIT_DIFFERS
        if self.truncation or self.stalled or self.steps == 0:
            return EXIT_INCOMPLETE
        return EXIT_IDENTICAL


def _value(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 200 else text[:197] + "..."


def format_report(report: ReplayReport) -> str:
    """The report as printed by ``python -m orchestrator replay``."""
    c = report.comparison
    lines = [
        f"replay of {report.name} ({report.component}, {report.mode}) against "
        f"{report.recording}: {'identical' if report.identical else 'DIFFERS'}",
    ]
    lines += [f"  note: {n}" for n in report.notes]
    if report.truncation:
        lines.append(
            f"  recording TRUNCATED (read up to: {report.truncation}); replayed what it holds"
        )
    if report.stalled:
        lines.append(f"  stopped early: {report.stalled}")
    first = c.first
    if first is not None:
        lines.append(
            f"  first divergence: {first.key} seq {first.seq} stamp {first.stamp_ns} ns "
            f"({first.stamp_ns / 1e9:.6f} s, step {first.step}), field {first.path}: "
            f"recorded {_value(first.recorded)} vs new {_value(first.new)}"
        )
    for key in c.keys():
        parts = [f"{c.identical[key]} identical"]
        if c.differing[key]:
            parts.append(f"{c.differing[key]} differing")
        if c.unverified[key]:
            parts.append(f"{c.unverified[key]} not checked (absent from the recording)")
        lines.append(f"  {key}: {', '.join(parts)}")
    if report.until_ns is None:
        lines.append(
            f"  {report.steps} of {report.traces} recorded steps replayed in {report.wall_s:.3f} s"
        )
    else:
        lines.append(
            f"  {report.steps} recorded steps up to {report.until_ns / 1e9:.3f} s replayed in "
            f"{report.wall_s:.3f} s; later ones not replayed nor checked"
        )
    if report.out is not None:
        lines.append(f"  wrote {report.out}")
    return "\n".join(lines)
