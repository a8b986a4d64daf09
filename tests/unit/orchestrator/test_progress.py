"""The launcher's progress bar of the plan's parts."""

from __future__ import annotations

import io

from bus_schemas import FsmState, Header, PlanPart
from orchestrator.progress import BAR_WIDTH, ProgressBar, progress_line

PARTS = (
    PlanPart(t_start_s=0.0, t_end_s=4.0, edge="transit", kind="transit"),
    PlanPart(t_start_s=4.0, t_end_s=6.0, edge="approach h1", kind="approach", handle="h1"),
    PlanPart(t_start_s=6.0, t_end_s=7.0, edge="retreat h1", kind="retreat", handle="h1"),
    PlanPart(t_start_s=7.0, t_end_s=9.0, edge="place", kind="place", object="box", surface="table"),
)


def state(name: str, part: int, t_s: float, transition: str = "") -> FsmState:
    header = Header(stamp_ns=int(t_s * 1e9), seq=0, source="fsm")
    return FsmState(header=header, state=name, part_index=part, transition=transition)


def bar_of(line: str) -> str:
    return line[1 : 1 + BAR_WIDTH]


def test_the_bar_fills_with_finished_parts_and_names_the_current_one() -> None:
    first = progress_line(PARTS, state("part:0", 0, 0.5))
    second = progress_line(PARTS, state("part:1", 1, 4.2))
    last = progress_line(PARTS, state("part:3", 3, 8.0))
    done = progress_line(PARTS, state("done", -1, 9.5))
    assert bar_of(first) == "." * BAR_WIDTH
    assert bar_of(second).count("#") == BAR_WIDTH // 4
    assert bar_of(last).count("#") == 3 * BAR_WIDTH // 4
    assert bar_of(done) == "#" * BAR_WIDTH
    assert "part 2/4 approach h1" in second
    assert "part 4/4 place box on table" in last
    assert "4.20 s sim" in second
    assert "done (4/4 parts)" in done


def test_before_the_plan_the_line_still_says_the_state() -> None:
    assert "init" in progress_line((), state("init", -1, 0.0))


def test_off_a_terminal_a_line_is_written_per_part_not_per_state() -> None:
    out = io.StringIO()
    bar = ProgressBar(out)
    bar.on_plan(PARTS)
    for i, t in enumerate((0.0, 0.1, 0.2, 4.0, 4.1)):
        part = 0 if t < 4.0 else 1
        bar.on_state(state(f"part:{part}", part, t), now_s=float(i))
    bar.on_state(state("done", -1, 9.0, transition="part:3 -> done"), now_s=10.0)
    lines = out.getvalue().splitlines()
    assert len(lines) == 4
    assert "part 1/4" in lines[0] and "part 2/4" in lines[1]
    assert "done" in lines[2] and lines[3].strip().startswith("part:3 -> done")


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_on_a_terminal_the_line_is_redrawn_in_place() -> None:
    out = _Tty()
    bar = ProgressBar(out, redraw_s=0.5)
    bar.on_plan(PARTS)
    bar.on_state(state("part:0", 0, 0.0), now_s=0.0)
    bar.on_state(state("part:0", 0, 0.1), now_s=0.1)  # too soon: not drawn
    bar.on_state(state("part:0", 0, 1.0), now_s=0.7)
    bar.close()
    text = out.getvalue()
    assert text.count("\r") == 2 and text.endswith("\n")
    assert "1.00 s sim" in text
