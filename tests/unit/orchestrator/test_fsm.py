"""The FSM's table and tick logic, on logical time, without processes."""

from __future__ import annotations

from dataclasses import replace

import pytest

from orchestrator.fsm import (
    TRANSITIONS,
    ErrorNorms,
    Event,
    FsmConfig,
    FsmState,
    Mode,
    PartInfo,
    Target,
    apply_event,
    detect_event,
    label,
    next_target,
)

CFG = FsmConfig(period_ns=100_000_000, converge_timeout_s=1.0)  # 0.1 s ticks
PARTS = (
    PartInfo.from_seconds(0.0, 0.3, "transit"),
    PartInfo.from_seconds(0.3, 0.5, "approach"),
    PartInfo.from_seconds(0.5, 0.7, "retreat"),
)
SMALL = ErrorNorms(0.0005, 0.01)
LARGE = ErrorNorms(0.01, 0.01)


def run(state: FsmState, errors: list[ErrorNorms | None], cfg: FsmConfig = CFG) -> list[FsmState]:
    seen = []
    for error in errors:
        state, event = detect_event(state, PARTS, error, cfg)
        if event is not None:
            state = apply_event(state, event, PARTS, cfg)
        seen.append(state)
    return seen


def started() -> FsmState:
    return apply_event(FsmState(), Event.PLAN, PARTS, CFG)


def test_every_table_entry_leaves_a_live_mode_and_final_modes_are_final() -> None:
    for (mode, _), target in TRANSITIONS.items():
        assert mode not in (Mode.DONE, Mode.FAILED, Mode.ABORTED)
        assert isinstance(target, Target)
    for final in (Mode.DONE, Mode.FAILED, Mode.ABORTED):
        for event in Event:
            assert next_target(final, event) is None
    assert next_target(Mode.ADVANCE, Event.ABORT) is Target.ABORTED
    assert next_target(Mode.ALIGN, Event.RUN_TIMEOUT) is Target.FAILED


def test_plan_starts_the_first_part_and_a_failed_plan_fails() -> None:
    state = started()
    assert (state.mode, state.part, state.t_plan_ns) == (Mode.ADVANCE, 0, 0)
    assert state.transition == "init -> part:0/advance"
    failed = apply_event(FsmState(), Event.PLAN_FAILED, PARTS, CFG)
    assert failed.mode is Mode.FAILED


def test_parts_run_in_turn_and_the_approach_waits_for_convergence() -> None:
    states = run(started(), [None] * 3 + [LARGE] * 3 + [SMALL] + [None] * 2 + [SMALL] + [None] * 2)
    labels = [label(s) for s in states]
    assert labels[2] == "part:1/align"  # transit done at 0.3 s: the approach holds first
    assert labels[3:6] == ["part:1/align"] * 3  # large error: keep holding
    assert labels[6] == "part:1/advance"  # converged
    assert labels[8] == "part:1/settle"
    assert labels[9] == "part:2/advance"  # converged again at the end of the approach
    assert states[-1].mode is Mode.DONE
    assert all(s.t_plan_ns <= PARTS[s.part].t_end_ns for s in states if s.part >= 0)


def test_holding_does_not_advance_plan_time() -> None:
    states = run(started(), [None] * 3 + [LARGE] * 5)
    assert {s.t_plan_ns for s in states[3:]} == {PARTS[1].t_start_ns}


def test_timeout_retreats_and_retries_once_then_fails() -> None:
    state = run(started(), [None] * 3)[-1]
    state = replace(state, mode=Mode.SETTLE, t_plan_ns=PARTS[1].t_end_ns)
    states = run(state, [LARGE] * 10)
    assert states[9].mode is Mode.RETREAT and states[9].retries == 1
    states = run(states[-1], [LARGE] * 2)
    assert states[-1].mode is Mode.ALIGN  # back at the start of the approach after 0.2 s
    states = run(states[-1], [LARGE] * 10)
    assert states[-1].mode is Mode.FAILED
    assert "did not converge" in states[-1].reason


def test_open_loop_follows_approach_parts_without_waiting() -> None:
    cfg = replace(CFG, open_loop=True)
    state = apply_event(FsmState(), Event.PLAN, PARTS, cfg)
    states = run(state, [None] * 7, cfg)
    assert states[-1].mode is Mode.DONE
    assert not any(s.mode in (Mode.ALIGN, Mode.SETTLE) for s in states)


@pytest.mark.parametrize("error", [None, ErrorNorms(0.0005, 0.5)])
def test_no_measurement_or_large_angle_is_not_convergence(error: ErrorNorms | None) -> None:
    state = replace(run(started(), [None] * 3)[-1], mode=Mode.ALIGN)
    states = run(state, [error] * 5)
    assert all(s.mode is Mode.ALIGN for s in states)
