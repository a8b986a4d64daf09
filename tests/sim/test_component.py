"""The simulator component under a scripted inbox: what it publishes at each tick, the barrier,
command handling (rejection, clipping), images and drops, determinism, encodings."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from pathlib import Path
from typing import TypeVar

import numpy as np
import pytest
from conftest import SCENARIO

from bus_schemas import (
    CameraImage,
    Event,
    GroundTruth,
    Header,
    JointCommand,
    JointState,
    Message,
    SampledFaults,
    decode,
    encode,
)
from components.runtime import InputBuffer, Stepper, build_component
from components.runtime.contract import ComponentError
from sim.component import SimComponent, SimConfig
from sim.errors import SimError
from sim.world import World

pytestmark = pytest.mark.sim
P = 5_000_000  # 200 Hz
TICKS = 65  # three camera periods (20 ticks each) + tick 0 + the last frame's 4-tick delay
ARM_1, ARM_2 = 1, 2
SPEED = 0.3  # rad/s on arm_1 for commands 0..19
M = TypeVar("M", bound=Message)


def _scenario_file(tmp: Path) -> Path:
    """The default scenario with 40 % dropped frames (so drops show up in 4 frames)."""
    text = SCENARIO.read_text().replace(
        "dropped_frames = { enabled = false, probability = 0.05 }",
        "dropped_frames = { enabled = true, probability = 0.4 }",
    )
    assert "probability = 0.4" in text
    path = tmp / "deburring_drops.toml"
    path.write_text(text)
    return path


def _command(k: int, names: tuple[str, ...]) -> JointCommand:
    """The scripted command of tick k (consumed by the sim at tick k + 1)."""
    v = [0.0] * len(names)
    if k < 20:
        v[ARM_1] = SPEED
    if 22 <= k < 25:
        v[ARM_2] = 100.0  # far beyond the limit: clipped
    if k == 20:
        names = (*names[:-1], "no_such_joint")
    if k == 21:
        v = v[:-1]
    header = Header(stamp_ns=k * P, seq=k, source="controller")
    return JointCommand(header=header, names=names, velocities_rad_s=tuple(v))


def _world(component: SimComponent) -> World:
    world = component.world
    assert isinstance(world, World)
    return world


class Run:
    """Outputs of one scripted run, per tick, and the barrier observations."""

    def __init__(self, component: SimComponent, seed: int) -> None:
        stepper = Stepper(component)
        buffer = InputBuffer(component.spec.inputs)
        state = component.initial_state(seed)
        self.names = tuple(_world(component).robot.joint_names)
        self.outputs: list[list[tuple[str, Message]]] = []
        self.inboxes: list[list[Message]] = []
        self.ready_before_command: list[bool] = []
        for k in range(TICKS):
            if k > 0:
                self.ready_before_command.append(not buffer.waiting_for(k * P))
                buffer.add("controller/command", _command(k - 1, self.names))
            assert buffer.waiting_for(k * P) == []
            inbox = buffer.take(k * P)
            self.inboxes.append([m for _, m in inbox])
            result = stepper.run(state, inbox, k * P)
            state = result.state
            self.outputs.append(result.published)
        self.state = state

    def of(self, topic: str, kind: type[M]) -> list[tuple[int, M]]:
        """(tick, message) of every output on `topic`, which carries `kind` only."""
        found = [(k, m) for k, out in enumerate(self.outputs) for t, m in out if t == topic]
        typed = [(k, m) for k, m in found if isinstance(m, kind)]
        assert len(typed) == len(found), f"{topic}: not all {kind.__name__}"
        return typed

    def encoded(self) -> list[bytes]:
        return [encode(m) for out in self.outputs for _, m in out]


@pytest.fixture(scope="module")
def component(tmp_path_factory: pytest.TempPathFactory) -> Iterator[SimComponent]:
    path = _scenario_file(tmp_path_factory.mktemp("scenario"))
    sim = SimComponent(SimConfig(scenario=str(path), image_width_px=160, image_height_px=120))
    yield sim
    sim.close()


@pytest.fixture(scope="module")
def run(component: SimComponent) -> Run:
    return Run(component, seed=11)


def test_spec_barrier_on_commands_with_one_tick_lag(component: SimComponent) -> None:
    spec = component.spec
    assert spec.name == "sim" and spec.period_ns == P
    command = spec.inputs["controller/command"]
    assert (command.policy, command.period_ns, command.lag_ns) == ("barrier", P, P)
    assert spec.inputs["controller/gripper"].policy == "async"
    assert set(spec.outputs) == {
        "sim/joint_state",
        "sim/ground_truth",
        "sim/faults",
        "sim/image",
        "sim/event",
    }


def test_tick_k_waits_for_command_k_minus_1_and_consumes_only_it(run: Run) -> None:
    assert not any(run.ready_before_command)  # tick k never runs before command(k-1)
    assert run.inboxes[0] == []  # tick 0: no command, zero command
    for k in range(1, TICKS):
        assert [m.header.stamp_ns for m in run.inboxes[k]] == [(k - 1) * P]


def test_tick_0_publishes_state_ground_truth_and_faults(run: Run) -> None:
    topics = [t for t, _ in run.outputs[0]]
    assert topics == ["sim/joint_state", "sim/ground_truth", "sim/faults"]  # image: tick 4
    state, truth, faults = (m for _, m in run.outputs[0][:3])
    assert isinstance(state, JointState) and isinstance(truth, GroundTruth)
    assert isinstance(faults, SampledFaults) and not run.of("sim/faults", SampledFaults)[1:]
    # Encoders read true + sampled offsets; odometry = true base + sampled offset.
    np.testing.assert_allclose(
        np.subtract(state.positions_rad, truth.joint_positions_rad),
        faults.encoder_offsets_rad,
        atol=1e-12,
    )
    assert state.base_odometry is not None
    assert state.base_odometry.x_m == pytest.approx(truth.base_pose.x_m + faults.base_offset.x_m)
    assert math.hypot(faults.base_offset.x_m, faults.base_offset.y_m) <= 0.05
    names = {o.name for o in truth.objects}
    assert {"drill_tip", "drill", "part", "camera:head"} <= names
    assert {f"hole:h{i}" for i in range(1, 5)} <= names
    assert state.names == run.names and len(state.velocities_rad_s) == len(run.names)


def test_command_k_moves_the_joints_from_tick_k_plus_1(run: Run, component: SimComponent) -> None:
    truth = dict(run.of("sim/ground_truth", GroundTruth))
    q = np.array([truth[k].joint_positions_rad for k in range(TICKS)])
    np.testing.assert_allclose(q[0], component.scenario.robot.home, atol=1e-6)
    # Commands 0..19 (arm_1 at SPEED) act during ticks 1..20: 20 ticks = 0.1 s.
    moved = q[20, ARM_1] - q[0, ARM_1]
    assert moved == pytest.approx(SPEED * 20 * P * 1e-9, abs=1e-3)
    assert q[1, ARM_1] > q[0, ARM_1] + 0.5 * SPEED * P * 1e-9
    others = [j for j in range(len(run.names)) if j not in (ARM_1, ARM_2)]
    np.testing.assert_allclose(q[20, others], q[0, others], atol=1e-4)
    states = dict(run.of("sim/joint_state", JointState))
    assert states[15].velocities_rad_s[ARM_1] == pytest.approx(SPEED, abs=0.02)


def test_malformed_commands_are_rejected_as_zero_commands(run: Run) -> None:
    events = [(k, e) for k, e in run.of("sim/event", Event) if e.kind == "command_rejected"]
    assert [k for k, _ in events] == [21, 22]  # commands 20 (bad name) and 21 (bad length)
    assert "no_such_joint" in events[0][1].message
    assert "10 joint names but 9 velocities" in events[1][1].message
    states = dict(run.of("sim/joint_state", JointState))
    assert abs(states[22].velocities_rad_s[ARM_1]) < 0.05  # stopped: zero command
    assert run.state.rejected_commands == 2


def test_commands_beyond_limits_are_clipped_and_reported(run: Run, component: SimComponent) -> None:
    events = [(k, e) for k, e in run.of("sim/event", Event) if e.kind == "command_clipped"]
    assert [k for k, _ in events] == [23]  # once, at the onset (commands 22..24)
    assert events[0][1].values == {"arm_2_joint": 100.0}
    assert run.state.clipped_ticks == 3
    # Three ticks at the limit, not at 100 rad/s: the joint settles limit x 15 ms further.
    limit = _world(component).robot.velocity_limit[ARM_2]
    truth = dict(run.of("sim/ground_truth", GroundTruth))
    moved = truth[40].joint_positions_rad[ARM_2] - truth[22].joint_positions_rad[ARM_2]
    assert moved == pytest.approx(limit * 3 * P * 1e-9, abs=2e-3)


def test_one_image_per_camera_period_and_dropped_frames_explicit(run: Run) -> None:
    images = run.of("sim/image", CameraImage)
    # taken at ticks 0, 20, 40, 60 (their stamps), published 4 ticks later
    assert [k for k, _ in images] == [4, 24, 44, 64]
    assert [m.header.stamp_ns for _, m in images] == [k * P for k in (0, 20, 40, 60)]
    dropped = [m for _, m in images if m.dropped]
    kept = [m for _, m in images if not m.dropped]
    assert dropped and kept, "seed 11 with p = 0.4 should drop some of the 4 frames, not all"
    assert all(m.pixels is None for m in dropped)
    for m in kept:
        assert m.encoding == "rgb8" and m.pixels is not None
        assert m.pixels.to_numpy().shape == (120, 160, 3)
        assert m.pixels.to_numpy().std() > 5.0  # a real picture, not a blank frame
    intr = images[0][1].intrinsics
    fy = 0.5 * 120 / math.tan(math.radians(45.0) / 2)
    assert (intr.fx_px, intr.cx_px, intr.cy_px) == pytest.approx((fy, 79.5, 59.5))
    assert run.state.frames == 4 and run.state.dropped_frames == len(dropped)


def test_a_delayed_frame_is_the_picture_taken_in_line(run: Run, component: SimComponent) -> None:
    """The renderer works while the ticks go on: what is published 4 ticks later is what an
    in-line render of the frame's own instant gives, bit for bit."""
    in_line = SimComponent(dataclasses.replace(component.config, image_delay_ticks=0))
    try:
        again = Run(in_line, seed=11)
    finally:
        in_line.close()
    inline_images = again.of("sim/image", CameraImage)
    assert [k for k, _ in inline_images] == [0, 20, 40, 60]
    assert [encode(m) for _, m in inline_images] == [
        encode(m) for _, m in run.of("sim/image", CameraImage)
    ]
    others = [[m for t, m in out if t != "sim/image"] for out in run.outputs]
    assert others == [[m for t, m in out if t != "sim/image"] for out in again.outputs]


def test_an_image_delay_of_a_frame_period_or_more_is_refused(component: SimComponent) -> None:
    with pytest.raises(ComponentError, match=r"image_delay_ticks must be in \[0, 20\)"):
        SimComponent(dataclasses.replace(component.config, image_delay_ticks=20))


def test_every_output_decodes_to_itself(run: Run) -> None:
    for out in run.outputs:
        for _, message in out:
            payload = encode(message)
            assert decode(payload) == message and encode(decode(payload)) == payload


def test_same_seed_and_commands_give_identical_bytes(run: Run, component: SimComponent) -> None:
    twin = SimComponent(component.config)
    try:
        again = Run(twin, seed=11)
    finally:
        twin.close()
    assert again.encoded() == run.encoded()


def test_steps_out_of_order_are_refused_and_no_render_has_no_images() -> None:
    sim = SimComponent(SimConfig(scenario=str(SCENARIO), render=False))
    try:
        state = sim.initial_state(0)
        state, outputs = sim.step(state, [], 0)
        assert "sim/image" not in sim.spec.outputs
        assert not any(isinstance(m, CameraImage) for m in outputs)
        with pytest.raises(SimError, match="deterministic, not pure"):
            sim.step(state, [], 2 * P)  # skips tick 1
        with pytest.raises(SimError, match="in order"):
            sim.step(dataclasses.replace(state, tick=0), [], 0)  # replays tick 0
    finally:
        sim.close()


def test_built_by_the_runtime_loader_and_config_errors_are_clear() -> None:
    sim = build_component("sim.component:SimComponent", {"scenario": str(SCENARIO)})
    assert isinstance(sim, SimComponent)
    assert sim.spec.period_ns == P and sim.world is None  # the world comes with the seed
    with pytest.raises(Exception, match=r"no_such\.toml"):
        build_component("sim.component:SimComponent", {"scenario": "no_such.toml"})
    with pytest.raises(Exception, match="publish_ground_truth_every"):
        build_component(
            "sim.component:SimComponent",
            {"scenario": str(SCENARIO), "publish_ground_truth_every": 0},
        )
