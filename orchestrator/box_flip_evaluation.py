"""Evaluation of a box-flip run from its recording (issue 10), for `summary.json`.

A run succeeds when the box ends upside down within 1 cm and 3° of its planned placement (the
task's `goal_in_surface` on the TRUE table) and the robot never fell. Balance is measured on
the true state every 20 ms: the support margin (signed distance of the centre of mass's ground
projection to the soles' support polygon, positive inside), whether a sole left the floor, and
the root's tilt (reported only: the pelvis leans by design when the robot reaches down). The
robot fell when its centre of mass left the support polygon or a sole lifted or rolled.

Two more balance figures say how steadily it stood (reported, not criteria): the SWAY, the
largest horizontal distance of the centre of mass from its mean over the half second around
it (a planned quasi-static motion stays well under a millimetre from that mean, a rocking
robot does not), and the SLIDE, the farthest a sole moved on the floor from where it stood.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from bus_schemas import FsmState, GroundTruth, HumanoidTruth, PlanFailed, SampledFaults
from components.planner.constraints.balance import sole_contacts, support_margin
from components.recorder.reader import McapLog
from components.robot_model import RobotModel, build_robot_model
from components.scenario import Scenario
from components.scenario.task import BoxFlipTask

MAX_POSITION_ERROR_M = 0.01
MAX_ANGLE_ERROR_RAD = float(np.radians(3.0))
UPSIDE_DOWN_COS = float(np.cos(np.radians(10.0)))  # box z within 10° of straight down
SOLE_LIFT_M = 0.02  # a sole this high above the floor has left it
SOLE_ROLL_COS = float(np.cos(np.radians(10.0)))  # or tilted this much: the robot is falling
MARGIN_EVERY_N_TICKS = 4  # support margin on every 4th tick (20 ms): ~30 µs each
SWAY_WINDOW_S = 0.5  # the sway is measured against the CoM's mean over this window


@dataclass
class BoxResult:
    """The box at the end of the run against its planned placement."""

    position_error_m: float = float("nan")
    angle_error_rad: float = float("nan")
    upside_down: bool = False


@dataclass
class BalanceResult:
    """The robot's balance over the run."""

    min_com_margin_m: float = float("nan")
    max_tilt_rad: float = float("nan")
    fell: bool = False
    max_sway_m: float = float("nan")
    max_sole_slide_m: float = float("nan")


@dataclass
class BoxFlipEvaluation:
    """What `summary.json` holds for a box flip (plus timings added by the launcher)."""

    box: BoxResult = field(default_factory=BoxResult)
    balance: BalanceResult = field(default_factory=BalanceResult)
    slip: dict[str, float] = field(default_factory=dict)
    success: bool = False
    final_state: str = ""
    failure: str = ""
    sim_time_s: float = 0.0
    faults: dict[str, object] = field(default_factory=dict)

    def to_json(self) -> dict[str, object]:
        return asdict(self)


def _poses(gt: GroundTruth) -> dict[str, npt.NDArray[np.float64]]:
    return {o.name: o.pose.matrix() for o in gt.objects}


def _angle(R: npt.NDArray[np.float64]) -> float:
    return float(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))


def box_result(
    T_world_box: npt.NDArray[np.float64],
    T_world_table: npt.NDArray[np.float64],
    goal_in_surface: npt.NDArray[np.float64],
) -> BoxResult:
    """The box's final pose against the planned placement on the (true) table."""
    T_goal = T_world_table @ goal_in_surface
    return BoxResult(
        position_error_m=float(np.linalg.norm(T_world_box[:3, 3] - T_goal[:3, 3])),
        angle_error_rad=_angle(T_goal[:3, :3].T @ T_world_box[:3, :3]),
        upside_down=bool(T_world_box[2, 2] <= -UPSIDE_DOWN_COS),
    )


def max_sway(com_xy: npt.ArrayLike, window_ticks: int) -> float:
    """The largest horizontal distance of the CoM from its centred moving mean (m).

    Args:
        com_xy: The CoM's ground projection at every tick, (n, 2).
        window_ticks: Ticks of the moving mean (odd: centred); fewer samples give nan.
    """
    c = np.asarray(com_xy, dtype=np.float64).reshape(-1, 2)
    if len(c) < window_ticks:
        return float("nan")
    kernel = np.ones(window_ticks) / window_ticks
    mean = np.stack([np.convolve(c[:, i], kernel, mode="valid") for i in range(2)], axis=1)
    centred = c[window_ticks // 2 : window_ticks // 2 + len(mean)]
    return float(np.linalg.norm(centred - mean, axis=1).max())


def _sway_window_ticks(stamps_ns: Sequence[int]) -> int:
    """`SWAY_WINDOW_S` in ticks of the humanoid truth (odd, so that the mean is centred)."""
    if len(stamps_ns) < 2:
        return 1
    tick_ns = float(np.median(np.diff(stamps_ns)))
    return 2 * round(SWAY_WINDOW_S * 1e9 / tick_ns / 2) + 1


class _BalanceLog:
    """The true balance of a run, sample by sample (see the module docstring)."""

    def __init__(self, robot: RobotModel) -> None:
        self.robot = robot
        self.contacts = sole_contacts(robot)
        self.data = robot.model.createData()
        self.margins: list[float] = []
        self.tilts: list[float] = []
        self.com_xy: list[tuple[float, float]] = []
        self.stamps: list[int] = []
        self.soles_off = False
        self.sole_start: list[npt.NDArray[np.float64]] = []
        self.slide = 0.0

    def add(self, truth: HumanoidTruth, q_joints: tuple[float, ...] | None) -> None:
        """One tick's truth, with the true joints of the same tick (None: not recorded)."""
        self.tilts.append(truth.tilt_rad)
        self.com_xy.append((truth.com_m[0], truth.com_m[1]))
        self.stamps.append(truth.header.stamp_ns)
        if q_joints is None or len(self.tilts) % MARGIN_EVERY_N_TICKS != 1:
            return
        root = truth.root_pose
        q = self.robot.compose_q((*root.position_m, *root.quaternion_xyzw), q_joints)
        self.margins.append(support_margin(self.robot, q, self.contacts))
        pin.framesForwardKinematics(self.robot.model, self.data, q)
        soles = [self.data.oMf[self.robot.frame_id(c.frame)] for c in self.contacts]
        self.soles_off = self.soles_off or any(
            T.translation[2] > SOLE_LIFT_M or T.rotation[2, 2] < SOLE_ROLL_COS for T in soles
        )
        where = [T.translation[:2].copy() for T in soles]
        self.sole_start = self.sole_start or where
        moved = (float(np.linalg.norm(a - b)) for a, b in zip(where, self.sole_start, strict=True))
        self.slide = max(self.slide, *moved)

    def result(self) -> BalanceResult:
        margins = self.margins
        return BalanceResult(
            min_com_margin_m=min(margins) if margins else float("nan"),
            max_tilt_rad=max(self.tilts),
            fell=self.soles_off or (bool(margins) and min(margins) < 0.0),
            max_sway_m=max_sway(self.com_xy, _sway_window_ticks(self.stamps)),
            max_sole_slide_m=self.slide if margins else float("nan"),
        )


def evaluate_box_flip(path: Path, scenario: Scenario) -> BoxFlipEvaluation:
    """Evaluate a box-flip run from its recording. Works on a truncated recording too."""
    task = scenario.task
    assert isinstance(task, BoxFlipTask)
    evaluation = BoxFlipEvaluation()
    balance = _BalanceLog(build_robot_model(scenario.robot_spec()))
    last: GroundTruth | None = None
    joints: dict[int, tuple[float, ...]] = {}
    topics = ["sim/ground_truth", "sim/humanoid_truth", "sim/faults", "fsm/state", "planner/plan"]
    for m in McapLog(path).iter_messages(topics):
        msg = m.decode()
        if isinstance(msg, GroundTruth):
            last = msg
            joints[msg.header.stamp_ns] = msg.joint_positions_rad
        elif isinstance(msg, HumanoidTruth):
            balance.add(msg, joints.pop(msg.header.stamp_ns, None))
        elif isinstance(msg, SampledFaults):
            evaluation.faults = {k: v for k, v in msg.details.items()}
            evaluation.slip = {k: v for k, v in msg.details.items() if k.startswith("slip_")}
        elif isinstance(msg, FsmState):
            evaluation.final_state = msg.state
            evaluation.sim_time_s = msg.header.stamp_ns * 1e-9
            if msg.state in ("failed", "aborted"):
                evaluation.failure = msg.reason
        elif isinstance(msg, PlanFailed):
            evaluation.failure = f"planner: {msg.reason} ({msg.subject})"
    if last is not None:
        poses = _poses(last)
        evaluation.box = box_result(
            poses[task.box.name], poses[task.surface.name], task.goal_in_surface.matrix()
        )
        evaluation.sim_time_s = max(evaluation.sim_time_s, last.header.stamp_ns * 1e-9)
    stood = bool(balance.tilts)
    if stood:
        evaluation.balance = balance.result()
    missed = _missed_criteria(evaluation.box, evaluation.balance, stood)
    evaluation.success = not missed
    if missed and not evaluation.failure:
        evaluation.failure = "; ".join(missed)
    return evaluation


def _missed_criteria(b: BoxResult, balance: BalanceResult, stood: bool) -> list[str]:
    """The success criteria the run missed, each said in words (empty: it succeeded)."""
    missed = []
    if not b.upside_down:
        missed.append("the box is not upside down")
    if not b.position_error_m <= MAX_POSITION_ERROR_M:
        missed.append(
            f"the box is {b.position_error_m * 1e3:.1f} mm from its placement "
            f"(max {MAX_POSITION_ERROR_M * 1e3:.0f})"
        )
    if not b.angle_error_rad <= MAX_ANGLE_ERROR_RAD:
        missed.append(
            f"the box is turned {np.degrees(b.angle_error_rad):.1f} deg from its placement "
            f"(max {np.degrees(MAX_ANGLE_ERROR_RAD):.0f})"
        )
    if not stood:
        missed.append("no humanoid state was recorded")
    elif balance.fell:
        missed.append("the robot fell")
    return missed


def format_box_flip_table(evaluation: BoxFlipEvaluation) -> str:
    """The results printed at the end of a box-flip run."""
    b, bal = evaluation.box, evaluation.balance
    verdict = "SUCCEEDED" if evaluation.success else "FAILED"
    lines = [
        f"box: upside down {b.upside_down}; position error {b.position_error_m * 1e3:.1f} mm, "
        f"angle error {np.degrees(b.angle_error_rad):.2f} deg",
        f"balance: min support margin {bal.min_com_margin_m * 1e3:.1f} mm, max tilt "
        f"{np.degrees(bal.max_tilt_rad):.2f} deg, fell {bal.fell}; sway {bal.max_sway_m * 1e3:.1f} "
        f"mm, sole slide {bal.max_sole_slide_m * 1e3:.1f} mm",
        f"final state {evaluation.final_state or '-'}; run {verdict}",
    ]
    if evaluation.failure:
        lines.append(f"failure: {evaluation.failure}")
    return "\n".join(lines)
