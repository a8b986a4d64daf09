"""The plan: the planned tool-tip path (forward kinematics along the trajectory) and base path."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import rerun as rr

from bus_schemas import Plan
from components.robot_model import RobotModel
from components.trajectory import trajectory_from_msg
from components.viz.robot_visuals import RobotPoser

PLAN = "plan"
KIND_COLORS = {
    "transit": (120, 120, 255, 255),
    "approach": (255, 140, 0, 255),
    "retreat": (0, 190, 120, 255),
    "transfer": (200, 80, 200, 255),
    "place": (200, 200, 40, 255),
}
OTHER_COLOR = (180, 180, 180, 255)


class PlanError(ValueError):
    """A plan that does not fit the robot model the viewer built."""


def sample_plan(
    msg: Plan, robot: RobotModel, tip_frame: str, dt_s: float
) -> list[tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]]:
    """Per part: (tool-tip positions (n, 3), base positions (n, 3)) along the plan.

    Raises:
        PlanError: If the plan's joints or configuration size are not the model's.
    """
    names = tuple(msg.trajectory.joint_names)
    if names and names != tuple(robot.spec.actuated_joints):
        raise PlanError(f"plan joints {names} differ from the model's {robot.spec.actuated_joints}")
    trajectory = trajectory_from_msg(msg.trajectory)
    if trajectory.q.shape[1] != robot.model.nq:
        raise PlanError(
            f"plan configurations have {trajectory.q.shape[1]} values, the model {robot.model.nq}"
        )
    poser = RobotPoser(robot)
    spans = [(p.t_start_s, p.t_end_s) for p in msg.parts] or [(0.0, trajectory.duration_s)]
    out = []
    for t0, t1 in spans:
        n = max(2, int(np.ceil((t1 - t0) / dt_s)) + 1)
        tips, bases = [], []
        for t in np.linspace(t0, t1, n):
            q = trajectory.evaluate(robot.model, float(t)).q
            poser.set_configuration(q)
            tips.append(poser.frame_pose(tip_frame)[:3, 3])
            bases.append((q[0], q[1], 0.005))
        out.append((np.array(tips), np.array(bases)))
    return out


def log_plan(
    stream: rr.RecordingStream, msg: Plan, robot: RobotModel, tip_frame: str, dt_s: float
) -> None:
    """Planned tool-tip path (one strip per part, coloured by edge kind) and base path."""
    paths = sample_plan(msg, robot, tip_frame, dt_s)
    kinds = [p.kind for p in msg.parts] or ["plan"]
    colors = [KIND_COLORS.get(k, OTHER_COLOR) for k in kinds]
    labels = [f"{i}: {k}" for i, k in enumerate(kinds)]
    stream.log(
        f"{PLAN}/tool_tip/planned",
        rr.LineStrips3D([tip for tip, _ in paths], colors=colors, radii=[0.002], labels=labels,
                        show_labels=False),
    )  # fmt: skip
    base = np.vstack([b for _, b in paths])
    stream.log(f"{PLAN}/base/planned", rr.LineStrips3D([base], colors=[(90, 90, 90, 255)],
                                                        radii=[0.004]))  # fmt: skip
