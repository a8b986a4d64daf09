"""The scenario loader: the default scenario, defaults, and errors that name file and field."""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from components.scenario import ScenarioError, load_scenario, parse_scenario

DEFAULT = Path(__file__).resolve().parents[3] / "scenarios" / "deburring.toml"


@pytest.fixture(scope="module")
def raw() -> dict[str, Any]:
    return tomllib.loads(DEFAULT.read_text())


def _error(data: dict[str, Any]) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        parse_scenario(data, "bad.toml")
    return info.value


def test_default_scenario_loads_and_meets_the_task_definition() -> None:
    s = load_scenario(DEFAULT)
    assert len(s.part.holes) >= 4 and len(s.part.tags) >= 2 and len(s.tool.tags) >= 1
    assert s.part.thickness_m >= 0.03
    for hole in s.part.holes:
        z = s.part.T_world_hole(hole.name)[2, 3]
        assert 0.8 <= z <= 1.2 and hole.diameter_m == pytest.approx(0.010)
        assert hole.depth_m == pytest.approx(0.015)
    assert s.tool.bit.diameter_m == pytest.approx(0.006)
    assert s.timing.control_hz == 200.0 and s.timing.steps_per_tick == 5
    assert s.faults.base_localisation.radius_m == pytest.approx(0.05)
    # The part is out of arm reach from the start pose: the base must drive 1-2 m.
    start = np.array([s.robot.base_start.x_m, s.robot.base_start.y_m])
    part_xy = s.part.pose.matrix()[:2, 3]
    assert 1.8 <= np.linalg.norm(part_xy - start) <= 3.0


def test_robot_spec_has_the_tool_frames_and_tag_map_has_every_tag() -> None:
    s = load_scenario(DEFAULT)
    names = [f.name for f in s.robot_spec().extra_frames]
    assert {"drill", "drill_tip", "drill_tag_10", "drill_tag_11"} <= set(names)
    tip = next(f for f in s.robot_spec().extra_frames if f.name == "drill_tip")
    np.testing.assert_allclose(tip.matrix(), s.T_holder_tip())
    tags = s.tag_map()
    assert set(tags) == {0, 1, 2, 3, 10, 11}
    assert tags[10].object_name == "drill" and tags[0].object_name == "part"


def test_hole_frame_points_into_the_plate() -> None:
    s = load_scenario(DEFAULT)
    T_part_hole = s.part.holes[0].T_part_hole()
    np.testing.assert_allclose(T_part_hole[:3, 2], [0.0, 0.0, -1.0])
    assert np.linalg.det(T_part_hole[:3, :3]) == pytest.approx(1.0)


def test_wrong_field_names_file_and_path(raw: dict[str, Any]) -> None:
    data = copy.deepcopy(raw)
    data["part"]["holes"][2]["diameter_m"] = -0.01
    err = _error(data)
    assert err.file == "bad.toml" and err.field == "part.holes[2].diameter_m"
    assert "bad.toml: part.holes[2].diameter_m" in str(err) and "> 0" in str(err)


def test_missing_field_is_named(raw: dict[str, Any]) -> None:
    data = copy.deepcopy(raw)
    del data["tool"]["bit"]["length_m"]
    assert _error(data).field == "tool.bit.length_m"


def test_unknown_field_is_an_error(raw: dict[str, Any]) -> None:
    data = copy.deepcopy(raw)
    data["camera"]["widht_px"] = 320
    err = _error(data)
    assert err.field == "camera.widht_px" and "unknown" in str(err)


def test_wrong_type_is_named(raw: dict[str, Any]) -> None:
    data = copy.deepcopy(raw)
    data["robot"]["postures"]["home"]["arm_1_joint"] = "folded"
    assert _error(data).field == "robot.postures.home.arm_1_joint"


def test_posture_must_list_every_joint(raw: dict[str, Any]) -> None:
    data = copy.deepcopy(raw)
    del data["robot"]["postures"]["home"]["head_2_joint"]
    assert _error(data).field == "robot.postures.home.head_2_joint"


def test_duplicate_tag_ids_rejected(raw: dict[str, Any]) -> None:
    data = copy.deepcopy(raw)
    data["tool"]["tags"][0]["id"] = 0
    assert "unique" in str(_error(data))


def test_defaults_fill_optional_sections(raw: dict[str, Any]) -> None:
    data = copy.deepcopy(raw)
    for key in ("timing", "camera", "faults", "obstacles"):
        data.pop(key)
    s = parse_scenario(data, "min.toml")
    assert s.timing.physics_dt_s == 0.001 and s.timing.control_hz == 200.0
    assert (s.camera.width_px, s.camera.height_px, s.camera.rate_hz) == (640, 480, 10.0)
    assert not s.faults.base_localisation.enabled and s.faults.tag_occlusions == ()
    assert s.obstacles == ()


def test_camera_intrinsics_follow_opencv_convention() -> None:
    s = load_scenario(DEFAULT)
    fx, fy, cx, cy = s.camera.intrinsics()
    assert fx == fy and (cx, cy) == (319.5, 239.5)
    assert 2 * np.degrees(np.arctan(240 / fy)) == pytest.approx(s.camera.fovy_deg)


def test_occlusion_needs_region_or_tag(raw: dict[str, Any]) -> None:
    data = copy.deepcopy(raw)
    data["faults"]["tag_occlusions"] = [{"t_start_s": 1.0}]
    assert _error(data).field == "faults.tag_occlusions[0]"
    data["faults"]["tag_occlusions"] = [{"tag_id": 99}]
    assert _error(data).field == "faults.tag_occlusions[0].tag_id"


def test_unreadable_and_invalid_toml(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="cannot read"):
        load_scenario(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[scenario\n")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(bad)
