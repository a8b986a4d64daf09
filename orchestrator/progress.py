"""The launcher's progress bar of the plan's parts (stderr, one line redrawn on a terminal).

The bar fills with the parts the FSM has finished; the label names the current part (its
kind and what it acts on) and the simulation time. Off a terminal (CI logs, a pipe) the line
is printed only when the part changes, so a log holds one line per part, not a spinner.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TextIO

from bus_schemas import FsmState, PlanPart

BAR_WIDTH = 24


def part_label(part: PlanPart) -> str:
    """What a part does, e.g. ``approach h2`` or ``place box on table``."""
    if part.kind == "place" and part.surface:
        return f"place {part.object or part.handle} on {part.surface}"
    return f"{part.kind} {part.handle or part.object}".rstrip()


def progress_line(parts: Sequence[PlanPart], state: FsmState) -> str:
    """One line: the bar, ``part i/n``, the current part's label and the simulation time."""
    sim = f"{state.header.stamp_ns / 1e9:7.2f} s sim"
    n = len(parts)
    if n == 0:
        return f"[{'.' * BAR_WIDTH}] {state.state:10} {sim}"
    finished = {"done": n}.get(state.state, max(state.part_index, 0))
    filled = round(BAR_WIDTH * finished / n)
    bar = "#" * filled + "." * (BAR_WIDTH - filled)
    if 0 <= state.part_index < n:
        where = f"part {state.part_index + 1}/{n} {part_label(parts[state.part_index])}"
    else:
        where = f"{state.state} ({finished}/{n} parts)"
    return f"[{bar}] {where:40} {sim}"


class ProgressBar:
    """Draws `progress_line` as FSM states come, on one redrawn line when `out` is a tty."""

    def __init__(self, out: TextIO, *, redraw_s: float = 0.5) -> None:
        self.out = out
        self.tty = out.isatty()
        self.redraw_s = redraw_s
        self.parts: tuple[PlanPart, ...] = ()
        self._last_key: tuple[str, int] | None = None
        self._last_draw_s = float("-inf")

    def on_plan(self, parts: Sequence[PlanPart]) -> None:
        self.parts = tuple(parts)

    def on_state(self, state: FsmState, now_s: float) -> None:
        """Draw if the part changed, or (on a tty) every `redraw_s` of wall time."""
        key = (state.state, state.part_index)
        changed = key != self._last_key
        if not changed and not (self.tty and now_s - self._last_draw_s >= self.redraw_s):
            return
        self._last_key, self._last_draw_s = key, now_s
        line = progress_line(self.parts, state)
        self.out.write(f"\r{line}" if self.tty else f"{line}\n")
        if state.transition:
            self.out.write(f"{'  ' if self.tty else '    '}{state.transition}: {state.reason}\n")
        self.out.flush()

    def close(self) -> None:
        if self.tty:
            self.out.write("\n")
            self.out.flush()
