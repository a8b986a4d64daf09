"""Evaluation of a run from its recording (DESIGN §12), for `summary.json`: deburring here,
the box flip in `box_flip_evaluation.py`.

A hole succeeds when the bit tip reaches the hole's depth (≥ 15 mm past the entry) and no
contact between the tool and the part exceeds 5 N while its parts run. Ground truth comes from
the simulator's own key, which no controller reads.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

from bus_schemas import FsmState, GroundTruth, Plan, PlanFailed, SampledFaults
from components.recorder.reader import McapLog
from components.scenario import Scenario
from orchestrator.box_flip_evaluation import (
    BoxFlipEvaluation,
    evaluate_box_flip,
    format_box_flip_table,
)

MAX_CONTACT_FORCE_N = 5.0
HOME_TOLERANCE_RAD = 0.05


@dataclass
class HoleResult:
    """Per hole, the names other tools read."""

    name: str
    success: bool = False
    depth_m: float = 0.0
    lateral_error_m: float = float("nan")
    angle_error_rad: float = float("nan")
    max_contact_force_n: float = 0.0
    visited: bool = False


@dataclass
class RunEvaluation:
    """What `summary.json` holds (plus timings added by the launcher)."""

    holes: list[HoleResult] = field(default_factory=list)
    success: bool = False
    final_state: str = ""
    failure: str = ""
    returned_home: bool = False
    sim_time_s: float = 0.0
    faults: dict[str, object] = field(default_factory=dict)

    def to_json(self) -> dict[str, object]:
        return asdict(self)


def _hole_of(handle: str, hole_names: set[str]) -> str | None:
    name = handle.rsplit("/", 1)[-1].removeprefix("hole:")
    return name if name in hole_names else None


def _windows(
    states: list[FsmState], plan: Plan, holes: set[str]
) -> dict[str, list[tuple[int, int]]]:
    """Sim-time windows (ns) during which each hole's parts were active."""
    windows: dict[str, list[tuple[int, int]]] = defaultdict(list)
    current: tuple[str, int] | None = None
    for s in states:
        hole = None
        if 0 <= s.part_index < len(plan.parts) and s.state.startswith("part:"):
            hole = _hole_of(plan.parts[s.part_index].handle, holes)
        if current and current[0] != hole:
            windows[current[0]].append((current[1], s.header.stamp_ns))
            current = None
        if hole and current is None:
            current = (hole, s.header.stamp_ns)
    if current and states:
        windows[current[0]].append((current[1], states[-1].header.stamp_ns))
    return windows


def _pose(gt: GroundTruth, name: str) -> npt.NDArray[np.float64] | None:
    for obj in gt.objects:
        if obj.name == name:
            return obj.pose.matrix()
    return None


def _measure_hole(result: HoleResult, truths: list[GroundTruth], depth_required_m: float) -> None:
    best = None
    for gt in truths:
        T_world_tip, T_world_hole = _pose(gt, "drill_tip"), _pose(gt, f"hole:{result.name}")
        if T_world_tip is None or T_world_hole is None:
            continue
        T_hole_tip = np.linalg.inv(T_world_hole) @ T_world_tip
        depth = float(T_hole_tip[2, 3])
        force = sum(c.force_n for c in gt.contacts)
        result.max_contact_force_n = max(result.max_contact_force_n, force)
        if best is None or depth > best[0]:
            cos = float(np.clip(T_hole_tip[2, 2], -1.0, 1.0))
            best = (
                depth,
                float(np.hypot(T_hole_tip[0, 3], T_hole_tip[1, 3])),
                float(np.arccos(cos)),
            )
    if best is not None:
        result.depth_m, result.lateral_error_m, result.angle_error_rad = best
        result.visited = True
    result.success = (
        result.visited
        and result.depth_m >= depth_required_m
        and result.max_contact_force_n <= MAX_CONTACT_FORCE_N
    )


def _read(
    path: Path, evaluation: RunEvaluation
) -> tuple[Plan | None, list[FsmState], list[GroundTruth]]:
    plan: Plan | None = None
    states: list[FsmState] = []
    truths: list[GroundTruth] = []
    topics = ["planner/plan", "fsm/state", "sim/ground_truth", "sim/faults"]
    for m in McapLog(path).iter_messages(topics):
        msg = m.decode()
        if isinstance(msg, Plan):
            plan = msg
        elif isinstance(msg, PlanFailed):
            evaluation.failure = f"planner: {msg.reason} ({msg.subject})"
        elif isinstance(msg, FsmState):
            states.append(msg)
        elif isinstance(msg, GroundTruth):
            truths.append(msg)
        elif isinstance(msg, SampledFaults):
            evaluation.faults = _faults_json(msg)
    return plan, states, truths


def evaluate_recording(path: Path, scenario: Scenario) -> RunEvaluation | BoxFlipEvaluation:
    """Evaluate a run from its recording, by the scenario's task. Works on a truncated
    recording too."""
    if scenario.task.kind == "box_flip":
        return evaluate_box_flip(path, scenario)
    return evaluate_deburring(path, scenario)


def evaluate_deburring(path: Path, scenario: Scenario) -> RunEvaluation:
    """Evaluate a deburring run from its recording."""
    evaluation = RunEvaluation()
    plan, states, truths = _read(path, evaluation)
    holes = {h.name: h for h in scenario.part.holes}
    if plan is not None:  # the task may be restricted to some holes (the request's goal)
        planned = {_hole_of(p.handle, set(holes)) for p in plan.parts} - {None}
        holes = {name: hole for name, hole in holes.items() if name in planned}
    evaluation.holes = [HoleResult(name) for name in holes]
    if states:
        evaluation.final_state = states[-1].state
        evaluation.sim_time_s = states[-1].header.stamp_ns * 1e-9
        if states[-1].state in ("failed", "aborted") and not evaluation.failure:
            evaluation.failure = states[-1].reason
    if plan is not None:
        windows = _windows(states, plan, set(holes))
        for result in evaluation.holes:
            inside = [
                gt
                for gt in truths
                if any(a <= gt.header.stamp_ns <= b for a, b in windows.get(result.name, []))
            ]
            _measure_hole(result, inside, holes[result.name].depth_m)
    if truths:
        final = np.array(truths[-1].joint_positions_rad)
        evaluation.returned_home = bool(
            np.all(np.abs(final - np.array(scenario.robot.home)) < HOME_TOLERANCE_RAD)
        )
    evaluation.success = (
        evaluation.final_state == "done"
        and all(h.success for h in evaluation.holes)
        and evaluation.returned_home
    )
    return evaluation


def _faults_json(msg: SampledFaults) -> dict[str, object]:
    b, t = msg.base_offset, msg.tool_offset
    return {
        "localisation_error": {
            "x_m": b.x_m,
            "y_m": b.y_m,
            "yaw_rad": b.yaw_rad,
            "distance_m": float(np.hypot(b.x_m, b.y_m)),
        },
        "drill_offset": {
            "position_m": list(t.position_m),
            "quaternion_xyzw": list(t.quaternion_xyzw),
            "distance_m": float(np.linalg.norm(t.position_m)),
        },
        "encoder_offsets_rad": list(msg.encoder_offsets_rad),
        **{k: v for k, v in msg.details.items()},
    }


def format_table(evaluation: RunEvaluation | BoxFlipEvaluation) -> str:
    """The results table printed at the end of a run."""
    if isinstance(evaluation, BoxFlipEvaluation):
        return format_box_flip_table(evaluation)
    columns = ("hole", "result", "depth mm", "lateral mm", "angle deg", "max F N")
    widths = (-8, -8, 9, 11, 10, 8)
    cells = (f"{c:<{-w}}" if w < 0 else f"{c:>{w}}" for c, w in zip(columns, widths, strict=True))
    lines = [" ".join(cells)]
    for h in evaluation.holes:
        verdict = "ok" if h.success else ("FAIL" if h.visited else "skipped")
        lines.append(
            f"{h.name:8} {verdict:8} {h.depth_m * 1e3:9.1f} {h.lateral_error_m * 1e3:11.2f} "
            f"{np.degrees(h.angle_error_rad):10.2f} {h.max_contact_force_n:8.2f}"
        )
    ok = sum(h.success for h in evaluation.holes)
    verdict = "SUCCEEDED" if evaluation.success else "FAILED"
    lines.append(
        f"{ok}/{len(evaluation.holes)} holes; final state {evaluation.final_state or '-'}; "
        f"back home: {evaluation.returned_home}; run {verdict}"
    )
    if evaluation.failure:
        lines.append(f"failure: {evaluation.failure}")
    return "\n".join(lines)
