"""`view RUN.mcap --save RUN.rrd` on a synthetic recording, read back with Rerun's reader."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from bus_schemas import TaskErrors
from components.recorder.reader import McapLog
from components.viz import SinkOptions, summarise_rrd
from components.viz.synthetic import BASE_OFFSET, SERVO_TASK
from orchestrator.view_cli import view_command

BODIES = ("base_footprint", "torso_lift_link", *(f"arm_{i}_link" for i in range(1, 8)),
          "head_1_link", "head_2_link")  # fmt: skip


@pytest.fixture(scope="module")
def rrd(rrd_path: Path) -> dict:
    return summarise_rrd(rrd_path)


def _buckets(stamps: list[int], period_ns: int) -> int:
    return len({s // period_ns for s in stamps})


def test_robots_are_posed_at_the_decimated_rate_over_the_whole_run(recording, rrd):
    log = McapLog(recording)
    stamps = [m.publish_time_ns for m in log.iter_messages(["sim/ground_truth"])]
    expected = _buckets(stamps, SinkOptions().robot_period_ns)
    assert expected == 41  # 2 s at 20 Hz, both ends
    for root in ("world/robot", "world/robot_believed"):
        for body in BODIES:
            e = rrd[f"{root}/{body}"]
            assert (e.rows, e.t_min_ns, e.t_max_ns) == (expected, min(stamps), max(stamps)), body
    mesh = rrd["world/robot/arm_2_link/arm_2_link_0"]
    assert mesh.rows == 0 and mesh.static_rows >= 2
    assert any(c.startswith("Mesh3D:") for c in mesh.components)
    assert rrd["world/robot_believed/arm_2_link/arm_2_link_0"].static_rows >= 2


def test_every_task_error_is_a_time_series_per_task_and_level(recording, rrd):
    series: Counter[str] = Counter()
    gaps: Counter[str] = Counter()  # a task leaving the hierarchy: one NaN row
    present: set[str] = set()
    for m in McapLog(recording).iter_messages(["controller/task_errors"]):
        msg = m.decode()
        assert isinstance(msg, TaskErrors)
        now = {f"errors/{task.name}/level_{task.level}" for task in msg.tasks}
        series.update(now)
        gaps.update(present - now)
        present = now
    assert f"errors/{SERVO_TASK}/level_1" in series
    assert gaps == {"errors/posture/level_1": 1}  # posture goes to level 2 on the approach
    for entity, n in series.items():
        assert rrd[f"{entity}/linear_m"].rows == n + gaps[entity]
        assert rrd[f"{entity}/angular_rad"].rows == n + gaps[entity]
    assert rrd["errors/base/level_0/linear_m"].t_max_ns == 2_000_000_000


def test_camera_images_tags_plan_fsm_and_logs(rrd):
    assert rrd["world/camera/head/image"].rows == 21
    assert rrd["world/camera/head/tags"].rows == 21
    assert any(c.startswith("Pinhole:") for c in rrd["world/camera/head"].components)
    assert rrd["plan/tool_tip/planned"].rows == 1
    assert rrd["plan/base/planned"].rows == 1
    assert rrd["plan/tool_tip/executed"].rows >= 3
    assert rrd["world/objects/drill_tip"].rows == 41
    assert rrd["fsm/state"].rows == 3  # the first state and two transitions
    assert rrd["fsm/part_index"].rows >= 41
    assert rrd["log/controller/event"].rows == 2
    assert rrd["log/sim/fault"].rows == 1
    for static in ("world/objects/part/holes/h1", "world/objects/part/tags/0",
                   "world/objects/stand_post", "world/objects/drill/bit"):  # fmt: skip
        assert rrd[static].static_rows >= 2 and rrd[static].rows == 0


def test_nothing_is_on_a_wall_clock_timeline(rrd_path):
    from rerun.chunk import RrdReader

    for chunk in RrdReader(rrd_path).stream():
        names = set(chunk.to_record_batch().schema.names)
        assert not names & {"log_time", "log_tick"}


def test_image_options_decimate_or_drop_the_pixels(recording, tmp_path):
    every = tmp_path / "every3.rrd"
    none = tmp_path / "none.rrd"
    assert view_command(recording, every, SinkOptions(image_every=3)) == 0
    assert view_command(recording, none, SinkOptions(images=False)) == 0
    a, b = summarise_rrd(every), summarise_rrd(none)
    assert a["world/camera/head/image"].rows == 7
    assert "world/camera/head/image" not in b
    assert b["world/camera/head/tags"].rows == 21  # detections are still drawn
    # (file sizes: bench/viz.py; with 64x48 test images they are within the sizes' noise)


def _translations(rrd_path: Path, entity: str) -> dict[int, tuple[float, ...]]:
    from rerun.chunk import RrdReader

    out = {}
    for chunk in RrdReader(rrd_path).stream():
        batch = chunk.to_record_batch()
        if batch.schema.metadata[b"rerun:entity_path"].decode() != f"/{entity}":
            continue
        if "Transform3D:translation" not in batch.schema.names:
            continue
        times = batch.column("sim_time").cast("int64").to_pylist()
        for t, rows in zip(times, batch.column("Transform3D:translation").to_pylist(), strict=True):
            out[t] = tuple(rows[0])
    return out


def test_believed_robot_is_off_by_the_localisation_error(rrd_path):
    path = rrd_path
    true = _translations(path, "world/robot/base_footprint")
    believed = _translations(path, "world/robot_believed/base_footprint")
    assert true.keys() == believed.keys() and len(true) == 41
    diffs = np.array([np.subtract(believed[t], true[t]) for t in true])
    np.testing.assert_allclose(diffs[:, :2], np.tile(BASE_OFFSET[:2], (41, 1)), atol=1e-6)


def test_view_without_display_says_so(recording, monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert view_command(recording, None, SinkOptions()) == 3
    assert "--save" in capsys.readouterr().err


def test_bad_recording_is_a_clear_error(tmp_path, capsys):
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"not an mcap")
    assert view_command(bad, tmp_path / "bad.rrd", SinkOptions()) == 2
    assert "bad.mcap" in capsys.readouterr().err
