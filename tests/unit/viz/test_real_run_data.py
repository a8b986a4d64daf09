"""What real runs carry and the viewer must draw: measured poses, ground-truth frames named as
the simulator names them, tasks that come and go, plans with joint names."""

from __future__ import annotations

from pathlib import Path

import msgspec
import numpy as np
import pytest
import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import RrdReader

from bus_schemas import GroundTruth, NamedPose, Plan, Pose
from components.recorder.mcap_writer import RecordingWriter
from components.recorder.reader import McapLog
from components.robot_model import build_robot_model
from components.scenario import load_scenario
from components.viz import RerunSink, default_blueprint, from_recording, summarise_rrd
from components.viz.plan_path import PlanError, sample_plan
from components.viz.synthetic import SERVO_TASK, VISION_OFFSET_M

SCENARIO = Path(__file__).parents[3] / "scenarios" / "deburring.toml"


def _rows(path: Path, entity: str, component: str) -> dict[int, list]:
    """sim time (ns) -> values of one component of one entity."""
    out = {}
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        if batch.schema.metadata[b"rerun:entity_path"].decode() != f"/{entity}":
            continue
        if component not in batch.schema.names:
            continue
        times = batch.column("sim_time").cast("int64").to_pylist()
        for t, value in zip(times, batch.column(component).to_pylist(), strict=True):
            if value is not None:
                out[t] = value
    return out


@pytest.fixture(scope="module")
def rrd(rrd_path: Path) -> dict:
    return summarise_rrd(rrd_path)


def test_measured_poses_are_drawn_and_cleared_when_not_seen(rrd):
    assert rrd["world/measured/part"].rows == 21  # every image
    drill = rrd["world/measured/drill"]
    assert drill.rows == 16 + 4  # seen in 4 images out of 5, cleared in the others
    assert "Clear:is_recursive" in drill.components
    assert any(c.startswith("TransformAxes3D:") for c in drill.components)
    assert any(c.startswith("Boxes3D:") for c in rrd["world/measured/drill/shape"].components)


def test_vision_error_against_the_truth_is_the_measurement_offset(rrd_path):
    position = _rows(rrd_path, "vision/drill/position_m", "Scalars:scalars")
    values = np.array([v[0] for v in position.values()])
    assert len(values) == 20 and np.isnan(values).sum() == 4  # a gap while not seen
    np.testing.assert_allclose(values[~np.isnan(values)], VISION_OFFSET_M, atol=1e-9)
    angles = np.array([v[0] for v in _rows(rrd_path, "vision/part/angle_rad",
                                           "Scalars:scalars").values()])  # fmt: skip
    np.testing.assert_allclose(angles, 0.0, atol=1e-6)


def test_camera_is_placed_at_the_true_camera_pose_of_its_image(recording, rrd_path):
    truth = {}
    for m in McapLog(recording).iter_messages(["sim/ground_truth"]):
        msg = m.decode()
        assert isinstance(msg, GroundTruth)
        truth[msg.header.stamp_ns] = {o.name: o.pose for o in msg.objects}["camera:head"]
    logged = _rows(rrd_path, "world/camera/head", "Transform3D:translation")
    assert len(logged) == 21
    for t, translation in logged.items():
        np.testing.assert_allclose(translation[0], truth[t].position_m, atol=1e-6)


def test_a_task_leaving_its_level_breaks_the_line(rrd_path):
    posture = _rows(rrd_path, "errors/posture/level_1/linear_m", "Scalars:scalars")
    last = max(posture)
    assert np.isnan(posture[last][0])  # level 1 is the servo task's on the approach


def test_part_pose_follows_the_truth_only_when_it_moves(rrd, recording, tmp_path):
    assert rrd["world/objects/part"].rows == 1  # static part: the nominal pose once
    scenario = load_scenario(SCENARIO)
    out = tmp_path / "moved.rrd"
    stream = rr.RecordingStream("test", recording_id="moved")
    stream.save(out)
    sink = RerunSink(stream, scenario)
    first = next(iter(McapLog(recording).iter_messages(["sim/ground_truth"]))).decode()
    assert isinstance(first, GroundTruth)
    true_part = {o.name: o.pose for o in first.objects}["part"]
    moved = Pose((2.25, 0.0, 1.0), true_part.quaternion_xyzw)
    objects = tuple(o if o.name != "part" else NamedPose("part", "world", moved)
                    for o in first.objects)  # fmt: skip
    for k, objs in enumerate((first.objects, objects, objects)):
        header = msgspec.structs.replace(first.header, stamp_ns=k * 5_000_000)
        sink.handle("sim/ground_truth", msgspec.structs.replace(first, header=header,
                                                                objects=objs))  # fmt: skip
    sink.flush()
    stream.disconnect()
    part = _rows(out, "world/objects/part", "Transform3D:translation")
    assert sorted(part) == [0, 5_000_000]
    np.testing.assert_allclose(part[5_000_000][0], (2.25, 0.0, 1.0))


def test_plan_with_other_joints_is_refused(recording):
    plan = next(iter(McapLog(recording).iter_messages(["planner/plan"]))).decode()
    assert isinstance(plan, Plan)
    robot = build_robot_model(load_scenario(SCENARIO).robot_spec())
    assert len(sample_plan(plan, robot, "drill_tip", 0.1)) == 3
    names = tuple(reversed(plan.trajectory.joint_names))
    other = msgspec.structs.replace(plan, trajectory=msgspec.structs.replace(
        plan.trajectory, joint_names=names))  # fmt: skip
    with pytest.raises(PlanError, match="plan joints"):
        sample_plan(other, robot, "drill_tip", 0.1)


def test_topics_not_shown_are_not_even_decoded(tmp_path):
    path = tmp_path / "garbage.mcap"
    writer = RecordingWriter(path, metadata={"run_id": "garbage"})
    writer.write("controller/step_trace", b"not a message", 0)
    writer.write("fsm/state", b"not a message either", 0)
    writer.close()
    stats = from_recording(path, save=tmp_path / "garbage.rrd")
    assert stats.rejected == 1 and not stats.counts


def _children(item: rrb.Container | rrb.View) -> list[rrb.Container | rrb.View]:
    assert isinstance(item, rrb.Container)
    return list(item.contents)


def test_one_error_plot_per_task_servoed_first():
    bp = default_blueprint(tasks=[("posture", False), (SERVO_TASK, True), ("base", False)],
                           servo_range_s=(1.0, 2.0))  # fmt: skip
    servo_row = _children(_children(_children(bp.root_container)[0])[1])
    names = [v.name for v in servo_row]
    assert names == [f"{SERVO_TASK} (servoed)", "base", "posture"]
