"""A box flip's FSM fails the run, and stops the robot, when a sole is leaving the floor."""

from __future__ import annotations

import pytest

from bus_schemas import FsmState as FsmStateMsg
from bus_schemas import Header, SegmentActivation, TaskError, TaskErrors
from components.controller.synthesis import HumanoidFrames
from orchestrator.fsm import Event, FsmState, Mode, PartInfo, Target, next_target
from orchestrator.fsm_component import (
    HUMANOID_SUPPORT_TASKS,
    FsmComponent,
    FsmComponentConfig,
    FsmComponentState,
)

PARTS = (PartInfo.from_seconds(0.0, 1.0, "transit"), PartInfo.from_seconds(1.0, 2.0, "place"))


def errors(left_lift_m: float, left_slide_m: float, now_ns: int) -> TaskErrors:
    def task(name: str, level: int, error: tuple[float, ...]) -> TaskError:
        linear = sum(e * e for e in error[:3]) ** 0.5
        return TaskError(name=name, level=level, error=error, linear_norm=linear,
                         angular_norm=0.0, measured=False)  # fmt: skip

    return TaskErrors(
        header=Header(stamp_ns=now_ns, seq=0, source="controller"),
        part_index=1,
        tasks=(
            task("foot_left_sole_link", 0, (left_slide_m, 0.0, -left_lift_m, 0.0, 0.0, 0.0)),
            task("foot_right_sole_link", 0, (0.001, 0.0, 0.0, 0.0, 0.0, 0.0)),
            task("posture", 2, (0.5, 0.5, 0.5)),  # not a support task, however large
        ),
    )


def settle(
    scenario: str, left_lift_m: float, left_slide_m: float = 0.0
) -> tuple[FsmStateMsg, SegmentActivation]:
    """One FSM tick while settling on the place part, the left sole `left_lift_m` above its
    place and slid `left_slide_m` along the floor."""
    fsm = FsmComponent(FsmComponentConfig(scenario=scenario))
    state = FsmComponentState(fsm=FsmState(mode=Mode.SETTLE, part=1, t_plan_ns=2_000_000_000),
                              parts=PARTS)  # fmt: skip
    now = 30_000_000_000
    _, out = fsm.step(state, [errors(left_lift_m, left_slide_m, now - 5_000_000)], now)
    (activation,) = [m for m in out if isinstance(m, SegmentActivation)]
    (msg,) = [m for m in out if isinstance(m, FsmStateMsg)]
    return msg, activation


def test_a_sole_leaving_the_floor_fails_a_box_flip_at_once_and_stops_the_robot() -> None:
    msg, activation = settle("scenarios/box_flip.toml", 0.006)
    assert msg.state == "failed"
    assert msg.reason == f"{Event.SUPPORT_LOST.value} on part 1"
    assert activation.stop


CASES = [
    ("scenarios/box_flip.toml", 0.0013, 0.014),  # the most a successful box flip saw (seeds 0-9)
    ("scenarios/deburring.toml", 0.5, 0.0),  # on wheels: no support task; a "sole" is ignored
]


@pytest.mark.parametrize(("scenario", "lift_m", "slide_m"), CASES)
def test_within_the_bound_or_without_support_tasks_the_part_goes_on(
    scenario: str, lift_m: float, slide_m: float
) -> None:
    msg, activation = settle(scenario, lift_m, slide_m)
    assert msg.state == "part:1/settle"
    assert not activation.stop


def test_support_lost_fails_from_every_live_mode() -> None:
    for mode in (Mode.ADVANCE, Mode.ALIGN, Mode.SETTLE, Mode.RETREAT):
        assert next_target(mode, Event.SUPPORT_LOST) is Target.FAILED


def test_the_support_tasks_are_the_controllers_sole_tasks() -> None:
    assert tuple(f"foot_{f}" for f in HumanoidFrames().feet) == HUMANOID_SUPPORT_TASKS
