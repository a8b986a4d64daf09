"""The barrier rule: when a tick may run and exactly what its inbox holds."""

from __future__ import annotations

import msgspec
import pytest

from bus_schemas import Header, JointCommand, JointState, ObjectPoses, Plan
from bus_schemas.samples import SAMPLES
from components.runtime import InputBuffer, InputSpec

P = 5_000_000


def state(stamp: int, seq: int = 0) -> JointState:
    return JointState(
        header=Header(stamp_ns=stamp, seq=seq, source="sim"),
        names=(),
        positions_rad=(),
        velocities_rad_s=(),
    )


def command(stamp: int, seq: int = 0) -> JointCommand:
    return JointCommand(
        header=Header(stamp_ns=stamp, seq=seq, source="controller"), names=(), velocities_rad_s=()
    )


def plan_stamped(stamp: int) -> Plan:
    plan = SAMPLES["planning.Plan/1"]()
    assert isinstance(plan, Plan)
    return msgspec.structs.replace(plan, header=Header(stamp_ns=stamp, seq=0, source="planner"))


def test_lag_zero_input_blocks_until_the_message_of_the_tick() -> None:
    buf = InputBuffer({"sim/joint_state": InputSpec("barrier", P, 0)})
    assert buf.waiting_for(0) == ["sim/joint_state"]
    buf.add("sim/joint_state", state(0))
    assert buf.waiting_for(0) == []
    assert buf.waiting_for(P) == ["sim/joint_state"]


def test_lagged_input_lets_the_first_tick_run_free() -> None:
    buf = InputBuffer({"controller/command": InputSpec("barrier", P, P)})
    assert buf.waiting_for(0) == []
    assert buf.waiting_for(P) == ["controller/command"]
    buf.add("controller/command", command(0))
    assert buf.waiting_for(P) == []


def test_inbox_holds_exactly_the_messages_due_whatever_arrived_early() -> None:
    buf = InputBuffer({"sim/joint_state": InputSpec("barrier", P, 0)})
    for k in range(3):  # ticks 0, 1 and 2 already arrived
        buf.add("sim/joint_state", state(k * P, k))
    inbox = buf.take(P)
    assert [m.header.seq for _, m in inbox] == [0, 1]
    assert [m.header.seq for _, m in buf.take(2 * P)] == [2]


def test_slower_producer_is_required_at_its_own_period() -> None:
    camera = 100_000_000  # a 10 Hz image consumed by a 200 Hz tick, 50 ms late
    buf = InputBuffer({"vision/object_poses": InputSpec("barrier", camera, 50_000_000)})
    assert buf.waiting_for(45_000_000) == []  # due time < 0: nothing required yet
    assert buf.waiting_for(50_000_000) == ["vision/object_poses"]
    buf.add(
        "vision/object_poses",
        ObjectPoses(header=Header(stamp_ns=0, seq=0, source="vision"), camera="head", frame="f"),
    )
    assert buf.waiting_for(145_000_000) == []
    assert buf.waiting_for(150_000_000) == ["vision/object_poses"]


def test_latched_input_waits_for_one_message_then_never_again() -> None:
    buf = InputBuffer({"planner/plan": InputSpec("latched")})
    assert buf.waiting_for(0) == ["planner/plan"]
    plan = plan_stamped(0)
    buf.add("planner/plan", plan)
    assert [m for _, m in buf.take(0)] == [plan]
    assert buf.waiting_for(10 * P) == []
    assert buf.take(10 * P) == []


def test_inbox_is_in_canonical_order_whatever_the_arrival_order() -> None:
    specs = {"sim/joint_state": InputSpec("async"), "controller/command": InputSpec("async")}
    a, b = InputBuffer(specs), InputBuffer(specs)
    messages = [
        ("sim/joint_state", state(P, 1)),
        ("controller/command", command(0, 0)),
        ("sim/joint_state", state(0, 0)),
    ]
    for topic, m in messages:
        a.add(topic, m)
    for topic, m in reversed(messages):
        b.add(topic, m)
    assert a.take(P) == b.take(P)


@pytest.mark.parametrize("lag", [0, P, 3 * P])
def test_barrier_never_runs_a_tick_with_a_missing_message(lag: int) -> None:
    buf = InputBuffer({"sim/joint_state": InputSpec("barrier", P, lag)})
    for k in range(10):
        t = k * P
        if t - lag >= 0:
            assert buf.waiting_for(t), f"tick {k} ran without state({t - lag})"
            buf.add("sim/joint_state", state(t - lag, k))
        assert buf.waiting_for(t) == []
        inbox = buf.take(t)
        assert all(m.header.stamp_ns <= t - lag for _, m in inbox)


def test_latched_input_with_lag_lets_the_first_ticks_run_without_it() -> None:
    buf = InputBuffer({"planner/plan": InputSpec("latched", 0, P)})
    assert buf.waiting_for(0) == []
    assert buf.waiting_for(P) == ["planner/plan"]
    buf.add("planner/plan", SAMPLES["planning.Plan/1"]())
    assert buf.waiting_for(P) == []


@pytest.mark.parametrize("policy", ["latched", "async"])
def test_an_early_message_waits_for_its_tick_whatever_the_policy(policy: str) -> None:
    # The plan asked for at tick 0 may arrive before tick 0 runs (a slow simulator start) or
    # after: either way tick 0 runs without it and tick P takes it, so the step traces of two
    # runs are the same.
    plan = plan_stamped(0)
    early = InputBuffer({"planner/plan": InputSpec(policy, 0, P)})  # type: ignore[arg-type]
    early.add("planner/plan", plan)
    assert early.take(0) == []
    late = InputBuffer({"planner/plan": InputSpec(policy, 0, P)})  # type: ignore[arg-type]
    assert late.take(0) == []
    late.add("planner/plan", plan)
    assert early.take(P) == late.take(P) == [("planner/plan", plan)]
    assert early.take(2 * P) == []
