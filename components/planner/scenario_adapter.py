"""Build a `PlanningProblem` from a deburring `Scenario` (holes = handles of a fixed part)."""

from __future__ import annotations

import re

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.planner.collision import CollisionChecker, build_geometry
from components.planner.config import DEFAULT_CONFIG, PlannerConfig
from components.planner.constraint_graph import build_constraint_graph
from components.planner.graph_spec import GraphSpec, Gripper, Handle, ObjectSpec
from components.planner.problem import CameraModel, HandleFrame, PlanningProblem, ToolTag
from components.planner.projector import JointBounds
from components.planner.self_collision import (
    derive_self_collision_pairs,
    tiago_self_collision_pairs,
)
from components.planner.shapes import WORLD, Shape
from components.robot_model import build_robot_model
from components.scenario import Scenario

_FINGER = re.compile(r"hand_(index|little|middle|ring|thumb|mrl)_")


def _tuple(T: npt.ArrayLike) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(float(x) for x in row) for row in np.asarray(T))


def _translation(x: float, y: float, z: float) -> npt.NDArray[np.float64]:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def scenario_graph_spec(scenario: Scenario, config: PlannerConfig) -> GraphSpec:
    """One virtual gripper on the bit tip, one symmetric handle per hole of the fixed part."""
    part = scenario.part
    return GraphSpec(
        grippers=(Gripper(scenario.tool.tip_frame, scenario.tool.tip_frame),),
        handles=tuple(
            Handle(
                f"{part.name}/{h.name}",
                part.name,
                (0.0, 0.0, 1.0),
                config.pregrasp_distance_m,
                True,
            )
            for h in part.holes
        ),
        objects=(ObjectSpec(part.name, movable=False),),
    )


def scenario_shapes(scenario: Scenario) -> tuple[Shape, ...]:
    """Tool boxes and bit (on the holder frame), the plate and the static obstacles."""
    tool, part = scenario.tool, scenario.part
    T_holder_tool = tool.pose_in_holder.matrix()
    shapes = [
        Shape(
            f"{tool.name}/{b.name}",
            "box",
            b.size_m,
            tool.holder_frame,
            _tuple(T_holder_tool @ b.pose.matrix()),
            "tool",
        )
        for b in tool.boxes
    ]
    T_bit = T_holder_tool @ tool.bit.pose.matrix() @ _translation(0, 0, tool.bit.length_m / 2)
    shapes.append(
        Shape(
            f"{tool.name}/bit",
            "cylinder",
            (tool.bit.diameter_m / 2, tool.bit.length_m, 0.0),
            tool.holder_frame,
            _tuple(T_bit),
            "bit",
        )
    )
    T_plate = part.pose.matrix() @ _translation(0, 0, -part.thickness_m / 2)
    shapes.append(
        Shape(
            f"{part.name}/plate",
            "box",
            (part.width_m, part.height_m, part.thickness_m),
            WORLD,
            _tuple(T_plate),
            "part",
        )
    )
    shapes += [
        Shape(o.name, "box", o.size_m, WORLD, _tuple(o.pose.matrix()), o.name)
        for o in scenario.obstacles
    ]
    return tuple(shapes)


def _tag_corners(scenario: Scenario) -> npt.NDArray[np.float64]:
    corners = []
    T_world_part = scenario.part.pose.matrix()
    for tag in scenario.part.tags:
        T = T_world_part @ tag.pose.matrix()
        h = tag.size_m / 2
        corners += [
            (T @ np.array([sx * h, sy * h, 0.0, 1.0]))[:3] for sx in (-1, 1) for sy in (-1, 1)
        ]
    return np.array(corners)


def _self_pairs(
    model: pin.Model,
    geom: pin.GeometryModel,
    groups: dict[str, str],
    q_home: npt.NDArray[np.float64],
) -> list[tuple[str, str]]:
    """Cached robot pairs free at home, plus tool-robot pairs free at home and neutral."""
    robot_pairs = set(tiago_self_collision_pairs())
    free = derive_self_collision_pairs(model, geom, [q_home, pin.neutral(model)], margin_m=0.005)
    moving = {"robot", "tool", "bit"}
    out = []
    for a, b in free:
        ga, gb = groups[a], groups[b]
        if ga not in moving or gb not in moving:
            continue
        if (a, b) in robot_pairs or ga != "robot" or gb != "robot":
            out.append((a, b))
    return out


def _limits(
    problem_robot, config: PlannerConfig
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    model = problem_robot.model
    v_max = np.asarray(model.velocityLimit, dtype=np.float64) * config.velocity_scale
    a_max = np.full(model.nv, config.joint_accel_rad_s2)
    v_max[:3] = (config.base_speed_m_s, config.base_speed_m_s, config.base_yaw_rate_rad_s)
    a_max[:3] = config.base_accel
    return v_max, a_max


def build_problem(scenario: Scenario, config: PlannerConfig = DEFAULT_CONFIG) -> PlanningProblem:
    """The planning problem of a deburring scenario: visit every hole in file order."""
    robot = build_robot_model(scenario.robot_spec())
    model = pin.Model(robot.model)
    part = scenario.part
    handles = []
    for hole in part.holes:
        depth = hole.depth_m + config.insertion_margin_m
        T = part.T_world_hole(hole.name) @ _translation(0, 0, depth)
        name = f"{part.name}/{hole.name}"
        fid = model.addFrame(pin.Frame(f"handle:{name}", 0, 0, pin.SE3(T), pin.FrameType.OP_FRAME))
        handles.append(
            HandleFrame(name, hole.name, int(fid), True, config.pregrasp_distance_m + depth)
        )
    corners = _tag_corners(scenario)
    centre = pin.SE3(np.eye(3), corners.mean(axis=0))
    look = model.addFrame(pin.Frame(f"look:{part.name}", 0, 0, centre, pin.FrameType.OP_FRAME))
    geom, groups = build_geometry(model, robot.collision_model, scenario_shapes(scenario))
    q_start = robot.compose_q(scenario.robot.base_start.as_tuple(), scenario.robot.home)
    pairs = _self_pairs(model, geom, groups, q_start)
    exact_only = [p for p in pairs if _FINGER.match(p[0]) or _FINGER.match(p[1])]
    checker = CollisionChecker(model, geom, groups, pairs, config.collision, exact_only)
    v_max, a_max = _limits(robot, config)
    bounds = JointBounds.from_model(model)
    cam = scenario.camera
    return PlanningProblem(
        robot=robot,
        model=model,
        graph=build_constraint_graph(scenario_graph_spec(scenario, config)),
        checker=checker,
        bounds=bounds,
        servo_bounds=bounds.shrunk(
            config.servo_margin_rad, config.servo_margin_m, _prismatic(model, bounds)
        ),
        q_start=q_start,
        home=np.array(scenario.robot.home),
        postures=tuple(
            (name, np.array(scenario.robot.posture(name)))
            for name, _ in scenario.robot.postures
            if name != "home"
        ),
        gripper=scenario.tool.tip_frame,
        gripper_frame_id=int(model.getFrameId(scenario.tool.tip_frame)),
        handles=tuple(handles),
        camera=CameraModel(
            int(model.getFrameId(cam.frame)), cam.intrinsics(), (cam.width_px, cam.height_px)
        ),
        look_target_frame_id=int(look),
        tag_corners_world=corners,
        tool_tags=tuple(
            ToolTag(int(model.getFrameId(f"{scenario.tool.name}_tag_{t.id}")), t.size_m)
            for t in scenario.tool.tags
        ),
        v_max=v_max,
        a_max=a_max,
        config=config,
    )


def _prismatic(model: pin.Model, bounds: JointBounds) -> npt.NDArray[np.bool_]:
    kinds = {j.idx_q: j.shortname() for j in model.joints[1:]}
    return np.array(["Prismatic" in kinds[int(i)] for i in bounds.q_index])
