"""The box-flip scenario: Talos, a table and a box in the one scenario format."""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from components.robot_model import reference_posture, talos_spec
from components.runtime.contract import ComponentError
from components.scenario import ScenarioError, load_scenario, parse_scenario
from components.scenario.for_component import scenario_for
from components.scenario.task import BoxFlipTask

BOX_FLIP = Path(__file__).resolve().parents[3] / "scenarios" / "box_flip.toml"


@pytest.fixture(scope="module")
def raw() -> dict[str, Any]:
    return tomllib.loads(BOX_FLIP.read_text())


def _error(data: dict[str, Any]) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(data, "bad.toml")
    return info.value


def test_box_flip_scenario_meets_the_issue() -> None:
    s = load_scenario(BOX_FLIP)
    task = s.task
    assert isinstance(task, BoxFlipTask)
    assert s.robot_spec().name == "talos" and len(s.robot_spec().actuated_joints) == 32
    assert s.camera.frame == "rgbd_rgb_optical_frame"
    box, table = task.box, task.surface
    assert box.mass_kg <= 1.5 and sorted(box.size_m) == [0.15, 0.20, 0.30]
    assert len(box.handles) >= 2 and len(box.tags) >= 2 and len(table.tags) >= 1
    # The box lies on the table at start, and its goal is on the table, upside down.
    T_world_table, T_world_box = table.pose.matrix(), box.pose.matrix()
    T_table_box = np.linalg.inv(T_world_table) @ T_world_box
    assert T_table_box[2, 3] == pytest.approx(table.top_z_m + box.size_m[2] / 2)
    goal = task.goal_in_surface.matrix()
    assert goal[2, 3] == pytest.approx(table.top_z_m + box.size_m[2] / 2)
    assert goal[:3, 2] @ T_table_box[:3, 2] == pytest.approx(-1.0)  # z turned over
    assert s.faults.object_slip.translation_m == pytest.approx(0.02)
    assert s.faults.object_slip.rotation_deg == pytest.approx(10.0)
    assert s.faults.surface_pose.enabled and s.faults.encoder_offsets.enabled
    grippers = {t.link: t.tags for t in s.robot.tagged_links}
    assert set(grippers) == {"gripper_left_base_link", "gripper_right_base_link"}
    gripper_tags = [t for tags in grippers.values() for t in tags]
    assert set(s.tag_map()) == {t.id for t in (*box.tags, *table.tags, *gripper_tags)}
    assert s.tag_map()[20].object_name == "box" and s.tag_map()[30].object_name == "table"
    assert s.tag_map()[40].object_name == "gripper_left_base_link"


def test_a_posture_from_the_srdf_takes_the_overrides() -> None:
    s = load_scenario(BOX_FLIP)
    half_sitting = reference_posture(talos_spec(), "half_sitting")
    joints = talos_spec().actuated_joints
    home = s.robot.home
    for name, value, reference in zip(joints, home, half_sitting, strict=True):
        assert value == (0.78 if name == "head_1_joint" else reference), name
    assert half_sitting[joints.index("leg_left_4_joint")] > 0.5  # knees bent: not neutral


def test_box_flip_errors_name_the_field(raw: dict[str, Any]) -> None:
    data = copy.deepcopy(raw)
    data["robot"]["postures"]["home"]["from_srdf"] = "crouching"
    assert _error(data).field == "robot.postures.home.from_srdf"
    data = copy.deepcopy(raw)
    data["task"]["kind"] = "juggling"
    assert _error(data).field == "task.kind"
    data = copy.deepcopy(raw)
    del data["box"]["handles"]
    assert _error(data).field == "box.handles"
    data = copy.deepcopy(raw)
    data["tool"] = {"name": "drill"}  # a deburring section in a box flip
    assert _error(data).field == "tool"
    data = copy.deepcopy(raw)
    data["surface"]["tags"][0]["id"] = 20  # also on the box
    assert "unique" in str(_error(data))


def test_tagged_link_errors_name_the_field(raw: dict[str, Any]) -> None:
    def error_of(change: Any) -> ScenarioError:
        data = copy.deepcopy(raw)
        change(data["robot"]["tagged_links"])
        return _error(data)

    wrong_link = error_of(lambda links: links[0].update(link="gripper_third_link"))
    assert wrong_link.field == "robot.tagged_links[0].link"
    assert "'gripper_third_link' is not a link of talos" in str(wrong_link)
    twice = error_of(lambda links: links[1].update(link=links[0]["link"]))
    assert twice.field == "robot.tagged_links[1].link" and "twice" in str(twice)
    no_tags = error_of(lambda links: links[0].update(tags=[]))
    assert no_tags.field == "robot.tagged_links[0].tags"
    on_the_box = error_of(lambda links: links[0]["tags"][0].update(id=20))
    assert "unique" in str(on_the_box)
    unknown = error_of(lambda links: links[0].update(colour="red"))
    assert "colour" in str(unknown)


def test_deburring_parts_of_a_box_flip_are_a_clear_error() -> None:
    s = load_scenario(BOX_FLIP)
    with pytest.raises(ScenarioError, match=r"task\.kind: deburring, got 'box_flip'"):
        _ = s.tool


def test_a_component_refuses_a_task_it_does_not_run_by_name() -> None:
    with pytest.raises(ComponentError, match=r"planner: .*box_flip task; .*handles deburring"):
        scenario_for("planner", BOX_FLIP)  # the default: deburring only
    both = scenario_for("fsm", BOX_FLIP, tasks=("deburring", "box_flip"))
    assert both.task.kind == "box_flip"
