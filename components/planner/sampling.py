"""Sampled, projected, collision-free pre-grasp configurations of a handle."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from components.planner.approach import ApproachLine, compute_approach
from components.planner.constraints import ConstraintSet, LookAtConstraint, pregrasp_constraint
from components.planner.problem import HandleFrame, PlanningProblem
from components.planner.projector import project
from components.planner.seeds import out_of_reach, pregrasp_seed

# Stages a sample goes through; a failure reports the furthest stage reached.
STAGES = ("out_of_reach", "not_visible", "in_collision", "approach_blocked")


class PregraspSample(NamedTuple):
    """A pre-grasp configuration and its approach line."""

    q: npt.NDArray[np.float64]
    approach: ApproachLine


class SampleOutcome(NamedTuple):
    """A sample, or None and the furthest stage that failed (one of `STAGES`)."""

    sample: PregraspSample | None
    failed_stage: str


def _in_image(problem: PlanningProblem, T_wc: object, points: npt.NDArray[np.float64]) -> bool:
    fx, fy, cx, cy = problem.camera.intrinsics
    w, h = problem.camera.size_px
    m = problem.config.fov_margin
    for p in points:
        u = T_wc.actInv(p)  # type: ignore[attr-defined]
        if u[2] <= 0.05:
            return False
        px, py = fx * u[0] / u[2] + cx, fy * u[1] / u[2] + cy
        if abs(px - cx) > m * w / 2 or abs(py - cy) > m * h / 2:
            return False
    return True


def _tool_tag_seen(
    problem: PlanningProblem, cs: ConstraintSet, frame_id: int, size_m: float
) -> bool:
    """A tool tag is seen when its corners are in the image and it faces the camera."""
    T_wt = cs.data.oMf[frame_id]
    T_wc = cs.data.oMf[problem.camera.frame_id]
    to_camera = T_wc.translation - T_wt.translation
    facing = float(T_wt.rotation[:, 2] @ to_camera) / float(np.linalg.norm(to_camera))
    if facing < np.cos(np.radians(problem.config.max_tag_view_angle_deg)):
        return False
    s = size_m / 2
    corners = np.array(
        [T_wt.act(np.array([x, y, 0.0])) for x, y in ((-s, s), (s, s), (s, -s), (-s, -s))]
    )
    return _in_image(problem, T_wc, corners)


def tags_visible(problem: PlanningProblem, q: npt.NDArray[np.float64]) -> bool:
    """Vision can servo at q: every part tag corner is in the image (with margin) and every
    tool tag is in the image and faces the camera (so the tool's pose is measured too)."""
    cs = ConstraintSet(problem.model, ())
    cs.compute(q)
    if not _in_image(problem, cs.data.oMf[problem.camera.frame_id], problem.tag_corners_world):
        return False
    return all(_tool_tag_seen(problem, cs, t.frame_id, t.size_m) for t in problem.tool_tags)


def sample_pregrasp(
    problem: PlanningProblem,
    handle: HandleFrame,
    q_current: npt.NDArray[np.float64],
    rng: np.random.Generator,
    free_base: bool,
    attempts: int,
) -> SampleOutcome:
    """Try `attempts` seeds (see `seeds.py`); return the first pre-grasp passing every stage.

    Stages: the pre-grasp pose projects (torso + arm; also the base for the random seeds of
    a `free_base` series, the others bring their base pose), the head's look-at at the tags'
    centre projects and every tag is in the image, the configuration is collision-free (and
    the folded arm at that base for a new base), and the approach line projects and is
    collision-free. Without `free_base`, a handle beyond the arm's reach bound fails at once.
    """
    if not free_base and out_of_reach(problem, handle, q_current):
        return SampleOutcome(None, STAGES[0])
    model = problem.model
    pre = ConstraintSet(
        model,
        (
            pregrasp_constraint(
                f"pregrasp {handle.name}",
                handle.frame_id,
                problem.gripper_frame_id,
                handle.symmetric,
                (0.0, 0.0, 1.0),
                handle.pregrasp_distance_m,
            ),
        ),
    )
    look = ConstraintSet(
        model, (LookAtConstraint("look", problem.camera.frame_id, problem.look_target_frame_id),)
    )
    body = {False: problem.arm_v[:8], True: np.r_[np.arange(3), problem.arm_v[:8]]}
    head = problem.arm_v[8:]
    best = 0
    for attempt in range(attempts):
        seed = pregrasp_seed(problem, handle, q_current, rng, free_base, attempt, attempts)
        first = project(
            pre, seed.q, body[seed.move_base], problem.servo_bounds, problem.config.projector
        )
        if not first.converged:
            continue
        best = max(best, 1)
        second = project(look, first.q, head, problem.bounds, problem.config.projector)
        if not second.converged or not tags_visible(problem, second.q):
            continue
        best = max(best, 2)
        q = second.q
        if not problem.checker.is_valid(q, "arm") or (
            free_base and not problem.checker.is_valid(problem.with_home(q), "arm")
        ):
            continue
        best = max(best, 3)
        line = compute_approach(problem, handle, q)
        if line is not None and tags_visible(problem, line.q[-1]):
            return SampleOutcome(PregraspSample(q, line), "")
    return SampleOutcome(None, STAGES[best])
