"""The box-flip planning problem: Talos with grasp frames, the graph, balance, checkers.

Built once from a box-flip `Scenario` and read-only afterwards. The box is not a joint of
the planning model (see `box_flip_collision`): while it lies on the table its pose is one of
the task's two placements (``start``, ``goal``) or an intermediate one a regrasp samples
(`box_flip.REGRASP_PLACEMENT`), while held it is rigidly attached to the holding
gripper's grasp frame, ``T_world_box = T_world_grasp(q) · T_handle_box``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import cast

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.planner.box_flip_collision import PlacementCheckers, box_flip_checkers
from components.planner.collision import CollisionChecker, CollisionConfig
from components.planner.constraint_graph import ConstraintGraph, build_constraint_graph
from components.planner.constraints.balance import (
    SoleContact,
    quasi_static_balance_constraints,
    sole_contacts,
)
from components.planner.constraints.constraint_set import Constraint
from components.planner.errors import InvalidPlanningInput
from components.planner.graph_spec import GraphSpec, Gripper, Handle, ObjectSpec
from components.planner.projector import JointBounds, ProjectorConfig
from components.robot_model import RobotModel, build_robot_model, reference_configuration
from components.robot_model.robot_spec import talos_spec
from components.robot_model.talos_grasp import TALOS_GRIPPERS, grasp_frame_name
from components.scenario import Scenario
from components.scenario.task import BoxFlipTask


def _inverse(T: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    # numpy's stubs widen inv() of a float64 matrix to floating[Any]; it stays float64
    return cast("npt.NDArray[np.float64]", np.linalg.inv(T))


@dataclass(frozen=True)
class BoxFlipConfig:
    """Settings of the box-flip search (effort bounded by counts, never by time).

    Attributes:
        grasp_samples: Random seeds projected onto a grasp, per route and hand.
        transfer_samples: Box paths (lift height, shift, turn direction) tried per hold.
        regrasp_samples: Intermediate placements tried per regrasp route.
        regrasp_between: Range of the fraction of the way from the start placement to the
            goal at which a regrasp's intermediate placement lies (its orientation is the
            start's or the goal's: one of the two holds turns the box over).
        home_vias: (back, up) hand offsets (m) tried in order when the straight free
            motion between a pre-grasp and the start posture collides: the hand first
            goes back (world -x) and up by them, then straight to the posture.
        tucked_elbow_rad: The elbow (``arm_<side>_4_joint``) folded, the hand at the shoulder:
            where a free motion home goes first when the straight one from the via swings
            the hand forward past the table's edge.
        pregrasp_distance_m: Pre-grasp distance behind a handle, along its approach axis.
        lift_height_m: Height of the pre-placement above its placement.
        flip_height_m: Range of the box-centre heights above its start placement at which
            the box turns over (it must clear the table: its half-diagonal is 17 cm).
        flip_shift_m: Range of the box's shift along world x (negative: towards the robot)
            while it turns.
        path_step_m: Largest translation step of a guided box or gripper path.
        path_step_rad: Largest rotation step of a guided box path.
        transit_step_rad: Largest joint step of a free (projected straight) motion.
        max_joint_jump_rad: Largest joint change between two consecutive path samples
            (larger means the projection jumped to another branch: the path is rejected).
        min_support_margin_m: Balance margin every configuration must keep.
        joint_margin_rad: The planned joints keep this far inside their limits (the cubic
            between two path samples may bulge a little past a joint riding its bound).
        servo_margin_rad: On the place (pre-placement to placement) the `servo_joints` keep
            this far inside their limits, so that the visual servo has room to correct the
            box's slip in the gripper (the half turn otherwise ends with the wrist at its
            bound). The transfer down to the pre-placement brings them in gradually (its bounds
            move from the joint margin's to these over its length: the arm reconfigures
            around the held box, no jump), both pulled towards the joints' mid-range. Not the
            slip's worst case (10° = 0.175 rad): here the wrist at its lower bound holds the
            forearm highest above the table, and each 0.01 rad of wrist room costs ~0.35 mm of
            forearm-table clearance (planned: 16.6 mm at the bound, 13.5 at 0.1, 10.2 at 0.175)
            that the place servo needs as much: a slip that tilts the box makes it lower the
            forearm (seed 5's slip takes 11-16 mm of it, seed 3's more than any wrist angle
            leaves).
        servo_joints: Name prefixes of the joints that keep `servo_margin_rad` on the place
            (those the servo turns and moves the held box with).
        look_at: Keep the box centre on the head camera's optical axis on approach, lift,
            transfer and place edges (while held, all the way: switching it on before the
            place would make the head jump).
        return_home: End with the free motion back to the start posture (False: the plan
            ends with the retreat from the placed box, the request goal ``placed``).
        look_out_of_handle_m: On the approach, the head looks at the point this far out of
            the handle along its approach axis (box and gripper tags both in view); during the
            lift its gaze slides from there to the box centre.
        velocity_scale: Fraction of the URDF velocity limits used.
        root_speed: Root linear (m/s) and angular (rad/s) velocity limit.
        path_speed: Largest speed along a path parameter (per second of path length).
        path_accel: Largest acceleration along a path parameter.
        collision: Security margins.
        transit_margin_m: World margin of free motions (transit edges) once the hand is off
            its line away from the pre-grasp (`_to_home`'s vias): they are not servoed, and
            the table stands up to 2 cm and 3° off its nominal pose (a run of the regrasp
            scenario brushed the table's near edge with a fingertip planned 10 mm from it).
        projector: Newton projector settings. Path samples, each projected from the
            previous one, take its slight null-space pull towards the start posture (it
            keeps the continuation off the joint limits; on the place and the transfer down
            to it, towards `BoxFlipProblem.servo_posture`); grasp samples take none. The
            damping is small, or the Newton steps stall near the arm's singularities.
    """

    grasp_samples: int = 40
    transfer_samples: int = 8
    regrasp_samples: int = 4
    regrasp_between: tuple[float, float] = (0.35, 0.65)
    home_vias: tuple[tuple[float, float], ...] = ((0.2, 0.05), (0.35, 0.05), (0.35, 0.15))
    tucked_elbow_rad: float = -2.2
    pregrasp_distance_m: float = 0.08
    lift_height_m: float = 0.04
    flip_height_m: tuple[float, float] = (0.14, 0.24)
    flip_shift_m: tuple[float, float] = (-0.12, 0.0)
    path_step_m: float = 0.004
    path_step_rad: float = 0.02
    transit_step_rad: float = 0.01
    max_joint_jump_rad: float = 0.08
    min_support_margin_m: float = 0.03
    joint_margin_rad: float = 0.005
    servo_margin_rad: float = 0.1
    servo_joints: tuple[str, ...] = ("arm", "torso")
    look_at: bool = True
    look_out_of_handle_m: float = 0.04
    return_home: bool = True
    velocity_scale: float = 0.5
    root_speed: tuple[float, float] = (0.3, 0.5)
    path_speed: float = 0.6
    path_accel: float = 0.6
    collision: CollisionConfig = field(
        default_factory=lambda: CollisionConfig(world_margin_m=0.01, self_margin_m=0.005)
    )
    transit_margin_m: float = 0.02
    projector: ProjectorConfig = field(
        default_factory=lambda: ProjectorConfig(
            tolerance=1e-9,
            max_iterations=60,
            damping=1e-10,
            posture_gain=0.05,
            posture_iterations=1,
        )
    )


@dataclass(frozen=True, eq=False)
class BoxFlipProblem:
    """Everything the box-flip search needs.

    Attributes:
        robot: Talos (its spec has the grippers' grasp frames).
        model: Its pinocchio model (the one every constraint and checker uses).
        graph: Constraint graph: grippers ``left``/``right``, handles ``box/<name>``.
        gripper_frames: Gripper name -> grasp frame id.
        T_box_handle: Handle name -> pose of the handle in the box frame (4x4).
        placements: ``start`` / ``goal`` -> `T_world_box` (4x4) lying on the table.
        T_world_surface: Table frame (4x4, nominal).
        surface_top_m: Height of the table top in the world.
        balance: Soles fixed at their start pose, CoM xy at the support centroid.
        contacts: Sole rectangles (support margin).
        camera_frame_id: Head camera optical frame.
        q_start: (nq,) start: half_sitting with the scenario's home posture.
        bounds: Joint position limits (`BoxFlipConfig.joint_margin_rad` inside the robot's).
        servo_bounds: Tighter ones for the place (`BoxFlipConfig.servo_margin_rad` further in).
        servo_posture: (nq,) `q_start` with the servo joints in the middle of their ranges:
            where the null-space pull goes on the place and the transfer down to it.
        moving_v: Velocity indices the projections move: all but the fingers' gripper joints
            and the hip yaws (which, left free, let the minimum-norm steps cross the thighs).
        legs_v: Root and leg velocity indices (balance-only projections of free motions).
        v_max: (nv,) velocity limits of the time parameterisation.
        checkers: See `box_flip_collision.box_flip_checkers`.
        placement_checkers: Builds the checker of another placement (a regrasp's).
        config: Settings.
    """

    robot: RobotModel
    model: pin.Model
    graph: ConstraintGraph
    gripper_frames: Mapping[str, int]
    T_box_handle: Mapping[str, npt.NDArray[np.float64]]
    placements: Mapping[str, npt.NDArray[np.float64]]
    T_world_surface: npt.NDArray[np.float64]
    surface_top_m: float
    balance: tuple[Constraint, ...]
    contacts: tuple[SoleContact, ...]
    camera_frame_id: int
    q_start: npt.NDArray[np.float64]
    bounds: JointBounds
    servo_bounds: JointBounds
    servo_posture: npt.NDArray[np.float64]
    moving_v: npt.NDArray[np.int64]
    legs_v: npt.NDArray[np.int64]
    v_max: npt.NDArray[np.float64]
    checkers: Mapping[str, CollisionChecker]
    placement_checkers: PlacementCheckers
    config: BoxFlipConfig

    @property
    def box_object(self) -> str:
        return self.graph.spec.objects[0].name

    def T_grasp_box(self, handle: str) -> npt.NDArray[np.float64]:
        """Pose of the box in the grasp frame of a gripper holding `handle` (4x4)."""
        return _inverse(self.T_box_handle[handle])


def box_flip_graph_spec(task: BoxFlipTask, config: BoxFlipConfig) -> GraphSpec:
    """Both grippers, one handle per box handle, the box movable on the table."""
    box = task.box
    return GraphSpec(
        grippers=tuple(Gripper(side, grasp_frame_name(side)) for side in TALOS_GRIPPERS),
        handles=tuple(
            Handle(f"{box.name}/{h.name}", box.name, (0.0, 0.0, 1.0), config.pregrasp_distance_m)
            for h in box.handles
        ),
        objects=(ObjectSpec(box.name, True, (task.surface.name,)),),
        surfaces=(task.surface.name,),
    )


def _start_configuration(robot: RobotModel, scenario: Scenario) -> npt.NDArray[np.float64]:
    q = reference_configuration(robot, "half_sitting")
    q[list(robot.actuated_q_index)] = scenario.robot.home
    base = scenario.robot.base_start
    T = pin.XYZQUATToSE3(q[:7])
    T = (
        pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, base.yaw_rad), np.array([base.x_m, base.y_m, 0.0]))
        * T
    )
    q[:7] = pin.SE3ToXYZQUAT(T)
    return q


def _velocity_indices(model: pin.Model, prefixes: tuple[str, ...]) -> list[int]:
    return [
        model.joints[j].idx_v
        for j in range(2, model.njoints)
        if model.names[j].startswith(prefixes)
    ]


def _inside(
    bounds: JointBounds, fixed: set[int], margin_rad: float, servo: set[int], servo_rad: float
) -> tuple[JointBounds, JointBounds]:
    """`bounds` moved inwards by `margin_rad` except for the joints that never move, and the
    same with the `servo` joints `servo_rad` further in (the trajectory's interpolation between
    samples may bulge past a bound the path rides by a little: `margin_rad` covers that)."""
    margin = np.array([0.0 if v in fixed else margin_rad for v in bounds.v_index.tolist()])
    tighter = np.where(np.isin(bounds.v_index, list(servo)), margin + servo_rad, margin)
    return bounds.inside(margin), bounds.inside(tighter)


def _middle(
    q: npt.NDArray[np.float64], limits: JointBounds, joints: set[int]
) -> npt.NDArray[np.float64]:
    """`q` with the `joints` (velocity indices) in the middle of their ranges."""
    out = q.copy()
    pick = np.isin(limits.v_index, list(joints))
    out[limits.q_index[pick]] = 0.5 * (limits.lower[pick] + limits.upper[pick])
    return out


def build_box_flip_problem(
    scenario: Scenario, config: BoxFlipConfig = BoxFlipConfig()
) -> BoxFlipProblem:
    """The planning problem of a box-flip scenario.

    Raises:
        InvalidPlanningInput: If the scenario is not a box flip on Talos.
    """
    task = scenario.task
    if not isinstance(task, BoxFlipTask) or scenario.robot.model != "talos":
        raise InvalidPlanningInput("task.kind", "the box-flip planner plans box_flip on talos")
    robot = build_robot_model(talos_spec())
    model = robot.model
    q_start = _start_configuration(robot, scenario)
    contacts = sole_contacts(robot)
    T_surface = task.surface.pose.matrix()
    placements = {
        "start": task.box.pose.matrix(),
        "goal": T_surface @ task.goal_in_surface.matrix(),
    }
    T_box_handle = {f"{task.box.name}/{h.name}": h.pose.matrix() for h in task.box.handles}
    holds = {
        f"{g}:{h}": (g, _inverse(T), (g,)) for g in TALOS_GRIPPERS for h, T in T_box_handle.items()
    }
    v_max = np.asarray(model.velocityLimit, dtype=np.float64) * config.velocity_scale
    v_max[:3], v_max[3:6] = config.root_speed
    checkers, placement_checkers = box_flip_checkers(
        robot, model, task.box, task.surface, placements, holds, config.collision,
        config.transit_margin_m,
    )  # fmt: skip
    legs = _velocity_indices(model, ("leg",))
    fixed = set(_velocity_indices(model, ("gripper", "leg_left_1", "leg_right_1")))
    servo = set(_velocity_indices(model, config.servo_joints)) - fixed
    limits = JointBounds.from_model(model)
    bounds, servo_bounds = _inside(
        limits, fixed, config.joint_margin_rad, servo, config.servo_margin_rad
    )
    return BoxFlipProblem(
        robot=robot,
        model=model,
        graph=build_constraint_graph(box_flip_graph_spec(task, config)),
        gripper_frames={side: robot.frame_id(grasp_frame_name(side)) for side in TALOS_GRIPPERS},
        T_box_handle=T_box_handle,
        placements=placements,
        T_world_surface=T_surface,
        surface_top_m=float(T_surface[2, 3] + task.surface.size_m[2] / 2),
        balance=quasi_static_balance_constraints(robot, q_start, contacts),
        contacts=contacts,
        camera_frame_id=robot.frame_id(scenario.camera.frame),
        q_start=q_start,
        bounds=bounds,
        servo_bounds=servo_bounds,
        servo_posture=_middle(q_start, limits, servo),
        moving_v=np.array([i for i in range(model.nv) if i not in fixed], dtype=np.int64),
        legs_v=np.array([*range(6), *legs], dtype=np.int64),
        v_max=v_max,
        checkers=checkers,
        placement_checkers=placement_checkers,
        config=config,
    )
