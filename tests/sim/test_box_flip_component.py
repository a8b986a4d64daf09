"""The simulator component on the box flip: Talos standing under zero commands for 1 s, the
root estimate, ground truth, faults and images it publishes, the gripper, determinism."""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path
from typing import TypeVar

import numpy as np
import pytest

from bus_schemas import (
    CameraImage,
    Event,
    GripperCommand,
    GroundTruth,
    Header,
    HumanoidTruth,
    JointCommand,
    JointState,
    Message,
    RootEstimate,
    SampledFaults,
    decode,
    encode,
)
from components.robot_model.talos_grasp import GRASP_DEPTH_M
from components.runtime import InputBuffer, Stepper
from components.scenario.task import BoxFlipTask
from sim.attachment import grasp_error
from sim.box_flip_world import BoxFlipWorld
from sim.component import SimComponent, SimConfig
from sim.poses import from_sapien, planar_matrix

pytestmark = pytest.mark.sim
BOX_FLIP = Path(__file__).resolve().parents[2] / "scenarios" / "box_flip.toml"
P = 5_000_000  # 200 Hz
TICKS = 201  # 1 s of simulation + tick 0
CLOSE_AT = 10  # a gripper close far from the box, consumed at this tick
OPEN_AT = 12
LEFT = "gripper_left_base_link"
M = TypeVar("M", bound=Message)


def _gripper(k: int) -> GripperCommand | None:
    """The scripted gripper command of tick k (consumed at tick k + 1)."""
    if k + 1 == CLOSE_AT:
        return GripperCommand(header=Header(stamp_ns=k * P, seq=0, source="controller"),
                              gripper="left", close=True, handle="box/left")  # fmt: skip
    if k + 1 == OPEN_AT:
        return GripperCommand(header=Header(stamp_ns=k * P, seq=1, source="controller"),
                              gripper="left", close=False)  # fmt: skip
    return None


class Run:
    """Outputs of a run under zero commands (and the scripted gripper), per tick."""

    def __init__(self, component: SimComponent, seed: int, ticks: int = TICKS) -> None:
        stepper = Stepper(component)
        buffer = InputBuffer(component.spec.inputs)
        state = component.initial_state(seed)
        names = tuple(_world(component).robot.joint_names)
        self.outputs: list[list[tuple[str, Message]]] = []
        for k in range(ticks):
            if k > 0:
                header = Header(stamp_ns=(k - 1) * P, seq=k - 1, source="controller")
                zero = JointCommand(header=header, names=names, velocities_rad_s=(0.0,) * 32)
                buffer.add("controller/command", zero)
                # one gripper message per tick, as the controller sends ("": nothing to do)
                idle = GripperCommand(header=header, gripper="", close=False)
                buffer.add("controller/gripper", _gripper(k - 1) or idle)
            assert buffer.waiting_for(k * P) == []
            result = stepper.run(state, buffer.take(k * P), k * P)
            state = result.state
            self.outputs.append(result.published)

    def of(self, topic: str, kind: type[M]) -> list[tuple[int, M]]:
        """(tick, message) of every output on `topic`, which carries `kind` only."""
        found = [(k, m) for k, out in enumerate(self.outputs) for t, m in out if t == topic]
        typed = [(k, m) for k, m in found if isinstance(m, kind)]
        assert len(typed) == len(found), f"{topic}: not all {kind.__name__}"
        return typed

    def payloads(self, topic: str) -> list[bytes]:
        return [encode(m) for out in self.outputs for t, m in out if t == topic]


@pytest.fixture(scope="module")
def component() -> Iterator[SimComponent]:
    sim = SimComponent(SimConfig(scenario=str(BOX_FLIP), image_width_px=160, image_height_px=120))
    yield sim
    sim.close()


@pytest.fixture(scope="module")
def run(component: SimComponent) -> Run:
    return Run(component, seed=3)


@pytest.fixture(scope="module")
def physics_only() -> Iterator[SimComponent]:
    sim = SimComponent(SimConfig(scenario=str(BOX_FLIP), render=False))
    yield sim
    sim.close()


def _world(component: SimComponent) -> BoxFlipWorld:
    world = component.world
    assert isinstance(world, BoxFlipWorld)
    return world


def _task(component: SimComponent) -> BoxFlipTask:
    task = component.scenario.task
    assert isinstance(task, BoxFlipTask)
    return task


def _named(truth: GroundTruth) -> dict[str, np.ndarray]:
    return {o.name: o.pose.matrix() for o in truth.objects}


def test_box_flip_spec_adds_the_root_estimate_and_humanoid_truth(component: SimComponent) -> None:
    spec = component.spec
    assert spec.period_ns == P
    assert spec.inputs["controller/command"].policy == "barrier"
    assert set(spec.outputs) == {
        "sim/joint_state",
        "sim/root_estimate",
        "sim/ground_truth",
        "sim/humanoid_truth",
        "sim/faults",
        "sim/image",
        "sim/event",
    }


def test_joint_state_and_root_estimate_of_32_joints_at_every_tick(run: Run) -> None:
    states, roots = run.of("sim/joint_state", JointState), run.of("sim/root_estimate", RootEstimate)
    assert [k for k, _ in states] == list(range(TICKS)) == [k for k, _ in roots]
    for k, state in states:
        assert isinstance(state, JointState) and state.header.stamp_ns == k * P
        assert len(state.names) == len(state.positions_rad) == len(state.velocities_rad_s) == 32
    for k, root in roots:
        assert isinstance(root, RootEstimate) and root.header.stamp_ns == k * P
        assert root.frame == "base_link"
    # Encoders read true + sampled offsets; without base_localisation the estimate is the truth.
    faults = run.of("sim/faults", SampledFaults)
    assert [k for k, _ in faults] == [0]
    offsets = faults[0][1].encoder_offsets_rad
    assert max(abs(o) for o in offsets) > 0.0
    truths = run.of("sim/ground_truth", GroundTruth)
    for (k, state), (_, truth) in zip(states, truths, strict=True):
        np.testing.assert_allclose(
            np.subtract(state.positions_rad, truth.joint_positions_rad), offsets, atol=1e-12
        )
        T_root = _named(truth)["root"]
        np.testing.assert_allclose(roots[k][1].pose.matrix(), T_root, atol=1e-12)
        assert state.base_odometry is not None
        assert state.base_odometry.x_m == pytest.approx(T_root[0, 3], abs=1e-12)


def test_talos_stands_and_the_box_stays_on_the_table(run: Run, component: SimComponent) -> None:
    truths = [m for _, m in run.of("sim/humanoid_truth", HumanoidTruth)]
    assert len(truths) == TICKS and all(isinstance(t, HumanoidTruth) for t in truths)
    assert max(t.tilt_rad for t in truths) < math.radians(0.5)
    first, last = truths[0], truths[-1]
    drift = np.subtract(last.root_pose.position_m, first.root_pose.position_m)
    assert np.linalg.norm(drift) < 0.005
    assert 0.8 < first.com_m[2] < 1.0  # Talos' centre of mass, about 0.87 m up
    links = _world(component).robot.articulation.links  # the world is at the last tick
    com = np.average(
        [from_sapien(link.entity_pose) @ (*from_sapien(link.cmass_local_pose)[:3, 3], 1.0)
         for link in links],
        axis=0,
        weights=[link.mass for link in links],
    )  # fmt: skip
    np.testing.assert_allclose(last.com_m, com[:3], atol=1e-5)  # the model's = PhysX's
    ground = [m for _, m in run.of("sim/ground_truth", GroundTruth)]
    box = _task(component).box
    T0, T1 = _named(ground[0]), _named(ground[-1])
    assert np.linalg.norm(T1["box"][:3, 3] - T0["box"][:3, 3]) < 0.002
    assert grasp_error(T1["box"], T0["box"])[1] < math.radians(0.5)
    height = (np.linalg.inv(T1["table"]) @ T1["box"])[2, 3] - box.size_m[2] / 2
    assert height == pytest.approx(_task(component).surface.top_z_m, abs=1e-3)
    assert any(c.body_b == "table" and c.force_n > 5.0 for c in ground[-1].contacts)  # ~9.8 N


def test_faults_at_tick_0_match_the_world(run: Run, component: SimComponent) -> None:
    faults = run.of("sim/faults", SampledFaults)[0][1]
    world, d = _world(component), faults.details
    dx, dy, dyaw = world.box_faults.surface_offset
    assert (d["surface_dx_m"], d["surface_dy_m"], d["surface_dyaw_rad"]) == (dx, dy, dyaw)
    np.testing.assert_allclose(faults.tool_offset.matrix(), world.box_faults.T_slip, atol=1e-12)
    slip = component.scenario.faults.object_slip
    assert 0.0 < d["slip_translation_m"] <= slip.translation_m
    assert 0.0 < d["slip_rotation_rad"] <= math.radians(slip.rotation_deg) + 1e-12
    T_table = _named(run.of("sim/ground_truth", GroundTruth)[0][1])["table"]
    nominal = _task(component).surface.pose.matrix()
    np.testing.assert_allclose(T_table[:2, 3] - nominal[:2, 3], (dx, dy), atol=1e-6)


def test_one_image_per_camera_period_with_intrinsics(run: Run) -> None:
    images = run.of("sim/image", CameraImage)
    taken = range(0, TICKS - 4, 20)  # published 4 ticks later (`image_delay_ticks`)
    assert [k for k, _ in images] == [k + 4 for k in taken]
    assert [m.header.stamp_ns for _, m in images] == [k * 5_000_000 for k in taken]
    fy = 0.5 * 120 / math.tan(math.radians(55.0) / 2)
    for _, m in images:
        assert not m.dropped and m.pixels is not None
        assert m.frame == "rgbd_rgb_optical_frame"
        assert m.pixels.to_numpy().shape == (120, 160, 3)
        assert m.pixels.to_numpy().std() > 5.0
        assert (m.intrinsics.fy_px, m.intrinsics.cx_px) == pytest.approx((fy, 79.5))


def test_gripper_closed_far_from_the_box_misses(run: Run, component: SimComponent) -> None:
    events = run.of("sim/event", Event)
    assert [(k, e.kind) for k, e in events] == [
        (CLOSE_AT, "gripper_missed"),
        (OPEN_AT, "gripper_opened"),
    ]
    missed = events[0][1]
    clearance = _task(component).box.handle("left").clearance_m
    assert missed.values["distance_m"] > 10 * clearance  # the hand hangs at the side
    assert "box/left" in missed.message and LEFT in missed.message
    truth = dict(run.of("sim/humanoid_truth", HumanoidTruth))
    assert all(t.held_by == "" and t.T_gripper_object is None for t in truth.values())


def test_every_output_decodes_to_itself(run: Run) -> None:
    for out in run.outputs:
        for _, message in out:
            payload = encode(message)
            assert decode(payload) == message and encode(decode(payload)) == payload


def test_same_seed_identical_bytes_other_seed_other_faults(
    run: Run, component: SimComponent, physics_only: SimComponent
) -> None:
    twin = SimComponent(component.config)
    try:
        again = Run(twin, seed=3)
    finally:
        twin.close()
    assert again.payloads("sim/joint_state") == run.payloads("sim/joint_state")
    assert [encode(m) for out in again.outputs for _, m in out] == [
        encode(m) for out in run.outputs for _, m in out
    ]
    faults = {}
    for seed in (3, 4):
        state = physics_only.initial_state(seed)
        _, outputs = physics_only.step(state, [], 0)
        faults[seed] = next(m for m in outputs if isinstance(m, SampledFaults))
    recorded = run.of("sim/faults", SampledFaults)[0][1]

    def drawn(f: SampledFaults) -> tuple[object, ...]:  # the intrinsics follow the image size
        details = {k: v for k, v in f.details.items() if not k.startswith("camera_")}
        return f.encoder_offsets_rad, f.tool_offset, details

    assert drawn(faults[3]) == drawn(recorded)
    a, b = faults[3], faults[4]
    assert a.encoder_offsets_rad != b.encoder_offsets_rad
    assert a.details["surface_dx_m"] != b.details["surface_dx_m"]
    assert a.tool_offset != b.tool_offset


def test_grasp_then_release_through_gripper_commands(physics_only: SimComponent) -> None:
    sim = physics_only
    state = sim.initial_state(5)
    state, _ = sim.step(state, [], 0)
    world = _world(sim)
    T_box_handle = world.task.box.handle("left").pose.matrix()
    T_link_grasp = world.T_link_grasp(LEFT)
    assert T_link_grasp is not None
    T_world_grasp = world.T_world_grasp(LEFT, T_link_grasp)
    world.set_box_pose(T_world_grasp @ np.linalg.inv(T_box_handle))

    def tick(k: int, command: GripperCommand) -> tuple[list[Event], HumanoidTruth]:
        nonlocal state
        state, outputs = sim.step(state, [command], k * P)
        events = [m for m in outputs if isinstance(m, Event)]
        return events, next(m for m in outputs if isinstance(m, HumanoidTruth))

    header = Header(stamp_ns=0, seq=0, source="controller")
    events, truth = tick(1, GripperCommand(header=header, gripper=LEFT, close=True))
    assert [e.kind for e in events] == ["gripper_grasped"]
    assert events[0].values["distance_m"] < 1e-4
    assert (truth.held_by, truth.held_object, truth.held_handle) == (LEFT, "box", "left")
    # the handle in the gripper's grasp frame (T_gripper_object is in the gripper link's)
    assert truth.T_gripper_object is not None
    T_held = np.linalg.inv(T_link_grasp) @ truth.T_gripper_object.matrix() @ T_box_handle
    assert grasp_error(T_held, np.array(world.box_faults.T_slip)) == pytest.approx(
        (0.0, 0.0), abs=1e-4
    )
    events, _ = tick(2, GripperCommand(header=header, gripper="right", close=True))
    assert [e.kind for e in events] == ["gripper_refused"]  # one holder at a time
    events, truth = tick(3, GripperCommand(header=header, gripper="left", close=False))
    assert [e.kind for e in events] == ["gripper_released"] and truth.held_by == ""


def test_root_estimate_carries_the_localisation_fault(tmp_path: Path) -> None:
    text = BOX_FLIP.read_text().replace(
        "[faults]\n", "[faults]\nbase_localisation = { enabled = true, radius_m = 0.05, "
        "yaw_deg = 3.0 }\n"
    )  # fmt: skip
    path = tmp_path / "box_flip_localisation.toml"
    path.write_text(text)
    sim = SimComponent(SimConfig(scenario=str(path), render=False))
    try:
        state = sim.initial_state(2)
        _, outputs = sim.step(state, [], 0)
        world = _world(sim)
        root = next(m for m in outputs if isinstance(m, RootEstimate))
        faults = next(m for m in outputs if isinstance(m, SampledFaults))
        joints = next(m for m in outputs if isinstance(m, JointState))
        o = faults.base_offset
        assert 0.0 < math.hypot(o.x_m, o.y_m) <= 0.05 and o.yaw_rad != 0.0
        T_true, T_est = world.T_world_root(), root.pose.matrix()
        # At the start (root above the start position): position + (dx, dy), heading + dyaw.
        np.testing.assert_allclose(T_est[:3, 3] - T_true[:3, 3], (o.x_m, o.y_m, 0.0), atol=1e-9)
        np.testing.assert_allclose(
            T_est[:3, :3], planar_matrix(0.0, 0.0, o.yaw_rad)[:3, :3] @ T_true[:3, :3], atol=1e-9
        )
        assert joints.base_odometry is not None
        assert joints.base_odometry.yaw_rad == pytest.approx(
            math.atan2(T_true[1, 0], T_true[0, 0]) + o.yaw_rad, abs=1e-9
        )
    finally:
        sim.close()


def test_the_grasp_frame_of_the_robot_model_is_where_the_hand_grasps() -> None:
    """The spec's ``gripper_left_grasp`` frame (0.155 m along the fingers, shared with the
    planner): a handle there is grasped, one at the link's origin is missed."""
    sim = SimComponent(SimConfig(scenario=str(BOX_FLIP), render=False))
    try:
        state, _ = sim.step(sim.initial_state(0), [], 0)
        world, T_box_handle = _world(sim), _task(sim).box.handle("left").pose.matrix()
        T_link_grasp = world.T_link_grasp(LEFT)
        assert T_link_grasp is not None
        assert T_link_grasp[:3, 3] == pytest.approx((0.0, 0.0, -GRASP_DEPTH_M))
        header = Header(stamp_ns=0, seq=0, source="controller")
        kinds = []
        for k, T_link_handle in enumerate((np.eye(4), T_link_grasp), start=1):
            T_world_handle = world.robot.link_pose(LEFT) @ T_link_handle
            world.set_box_pose(T_world_handle @ np.linalg.inv(T_box_handle))
            state, outputs = sim.step(state, [GripperCommand(header=header, gripper="left",
                                                             close=True)], k * P)  # fmt: skip
            kinds += [m.kind for m in outputs if isinstance(m, Event)]
        assert kinds == ["gripper_missed", "gripper_grasped"]
    finally:
        sim.close()
