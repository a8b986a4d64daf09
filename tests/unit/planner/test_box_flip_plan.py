"""The box flip planned on the constraint graph, checked every 20 ms along its trajectory.

What the controller and the simulator rely on: both soles stay put, the centre of mass keeps
3 cm inside the support polygon, nothing collides (self, robot × table, box × table except
where the box is lifted off or put down), a gripper holds the box's handle from each lift to
the next place, the joints stay in their limits, and the box ends upside down where the task
says. Two scenarios: `box_flip` (one hand turns the box) and `box_flip_regrasp` (the start is
out of one hand's reach and the goal out of the other's: the search has to put the box down
in between and take it with the other hand). Each is planned once for the module (and once
more for determinism).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import NamedTuple

import numpy as np
import numpy.typing as npt
import pinocchio as pin
import pytest

from bus_schemas import Header, Plan, PlanFailed, PlanRequest
from components.planner import plan_scenario, scenario_graph
from components.planner.box_flip import BoxFlipSearch, search_box_flip
from components.planner.box_flip_problem import BoxFlipProblem, build_box_flip_problem
from components.planner.box_guides import hand_at
from components.planner.collision import CollisionChecker
from components.planner.component import PlannerComponent, PlannerComponentConfig
from components.planner.constraints import ConstraintSet
from components.planner.constraints.balance import support_margin
from components.planner.projector import JointBounds, project
from components.planner.result import PlannedPath, PlanPart
from components.scenario import load_scenario
from components.scenario.objects import Tag
from components.scenario.settings import CameraSettings
from components.scenario.task import BoxFlipTask
from components.trajectory import trajectory_from_msg

SCENARIOS = Path(__file__).resolve().parents[3] / "scenarios"
SCENARIO = SCENARIOS / "box_flip.toml"
SEED = 0
DT_S = 0.02
HELD = ("lift", "transfer", "place")  # edge kinds on which a gripper carries the box
TOUCHING = ("lift", "place")  # the box may touch the table (leaves or reaches it)


class Flip(NamedTuple):
    scenario: Path
    problem: BoxFlipProblem
    search: BoxFlipSearch
    plan: PlannedPath

    def placement_at(self, t: float) -> int:
        """Which of the search's placements the box lies at when no hand holds it at `t`."""
        return sum(p.kind == "place" and p.t_end_s <= t for p in self.plan.parts)


def _plan(scenario: Path) -> Flip:
    problem = build_box_flip_problem(load_scenario(scenario))
    search = search_box_flip(problem, SEED)
    assert isinstance(search.result, PlannedPath), search.result
    return Flip(scenario, problem, search, search.result)


@pytest.fixture(scope="module")
def flip() -> Flip:
    return _plan(SCENARIO)


@pytest.fixture(scope="module")
def regrasp() -> Flip:
    return _plan(SCENARIOS / "box_flip_regrasp.toml")


@pytest.fixture(params=["one hand", "regrasp"])
def any_flip(request: pytest.FixtureRequest) -> Flip:
    return request.getfixturevalue("flip" if request.param == "one hand" else "regrasp")


def _part_at(parts: tuple[PlanPart, ...], t: float) -> PlanPart:
    return next((p for p in parts if p.t_start_s <= t <= p.t_end_s), parts[-1])


def _box_in_hand(
    problem: BoxFlipProblem, data: pin.Data, part: PlanPart
) -> npt.NDArray[np.float64]:
    """World pose (4x4) of the box held by `part`'s gripper at its handle."""
    T_grasp = data.oMf[problem.gripper_frames[part.gripper]].homogeneous
    return T_grasp @ problem.T_grasp_box(part.handle)


def _box_corners(
    problem: BoxFlipProblem, T_box: npt.NDArray[np.float64]
) -> npt.NDArray[np.float64]:
    task = load_scenario(SCENARIO).task  # the same box in both scenarios
    assert isinstance(task, BoxFlipTask)
    half = np.array(task.box.size_m) / 2
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    return (signs * half) @ T_box[:3, :3].T + T_box[:3, 3]  # (8, 3)


def _pose_error(T_a: npt.NDArray[np.float64], T_b: npt.NDArray[np.float64]) -> tuple[float, float]:
    err = pin.log6(pin.SE3(T_a).actInv(pin.SE3(T_b)))
    return float(np.linalg.norm(T_a[:3, 3] - T_b[:3, 3])), float(np.linalg.norm(err.angular))


HOLD_KINDS = ["transit", "approach", "lift", "transfer", "transfer", "place", "retreat", "transit"]


def test_the_search_realises_a_route_of_the_graph(flip: Flip) -> None:
    chosen = [a for a in flip.search.attempts if a.ok]
    assert len(chosen) == 1 and flip.search.attempts[-1].ok
    assert [p.kind for p in flip.plan.parts] == HOLD_KINDS
    held = {(p.gripper, p.handle) for p in flip.plan.parts if p.kind in HELD}
    assert len(held) == 1  # one grasp carries the flip (the wrist turn)
    assert chosen[0].route.startswith("one hand")
    assert len(flip.search.placements) == 2


def test_out_of_one_hands_reach_the_search_hands_the_box_over_through_the_table(
    regrasp: Flip,
) -> None:
    """Every one-hand route fails (saying why), then a regrasp route is realised: one hand
    puts the box down on an intermediate placement, the other takes it to the goal."""
    attempts = regrasp.search.attempts
    assert attempts[-1].ok and not any(a.ok for a in attempts[:-1])
    one_hand = [a for a in attempts if a.route.startswith("one hand")]
    assert len(one_hand) == 4 and all(a.reason for a in one_hand)
    assert attempts[-1].route.startswith("regrasp")
    assert [p.kind for p in regrasp.plan.parts] == HOLD_KINDS * 2
    holds = [(p.gripper, p.handle) for p in regrasp.plan.parts if p.kind == "lift"]
    assert len(holds) == 2 and holds[0][0] != holds[1][0]  # the other gripper takes it
    start, middle, goal = regrasp.search.placements
    assert middle[2, 3] == pytest.approx(start[2, 3], abs=1e-9)  # lying on the table
    between = (middle[:3, 3] - start[:3, 3]) @ (goal[:3, 3] - start[:3, 3])
    assert 0.0 < between < np.sum((goal[:3, 3] - start[:3, 3]) ** 2)


def test_every_sample_is_balanced_collision_free_and_on_its_constraints(any_flip: Flip) -> None:
    flip = any_flip
    p, plan, m = flip.problem, flip.plan, flip.problem.model
    traj = plan.trajectory
    soles = ConstraintSet(m, p.balance[:2])
    tables = [p.placement_checkers.at(T) for T in flip.search.placements]
    limits = JointBounds.from_model(m)  # the robot's, not the planner's (tighter) ones
    data = m.createData()
    top = p.surface_top_m
    worst = {"sole": 0.0, "margin": np.inf, "grasp": 0.0}
    for t in np.arange(0.0, traj.duration_s + DT_S / 2, DT_S):
        q = traj.evaluate(m, float(t)).q
        part = _part_at(plan.parts, float(t))
        worst["sole"] = max(worst["sole"], soles.error(q))
        worst["margin"] = min(worst["margin"], support_margin(p.robot, q, p.contacts))
        assert limits.contains(q, 1e-9), f"joint limit at t = {t:.2f}"
        pin.framesForwardKinematics(m, data, q)
        if part.kind in HELD:
            checker = p.checkers[f"held:{part.gripper}:{part.handle}"]
            pairs = checker.colliding_pairs(q, "exact")
            if part.kind in TOUCHING:  # resting on or leaving the table: no deeper than it
                pairs = [pr for pr in pairs if set(pr) != {"box", "table"}]
                lowest = _box_corners(p, _box_in_hand(p, data, part))[:, 2].min()
                assert lowest >= top - 1e-4, f"box in the table at t = {t:.2f}"
        else:
            checker = tables[flip.placement_at(float(t))]
            hand = f"gripper_{part.gripper}_" if part.gripper else "-"
            pairs = [
                pr
                for pr in checker.colliding_pairs(q, "exact")
                if not ("box" in pr and any(n.startswith(hand) for n in pr))
            ]  # the approaching hand comes to rest against the box's face
        assert not pairs, f"collision at t = {t:.2f} ({part.kind}): {pairs}"
    assert worst["sole"] < 1e-4
    assert worst["margin"] >= 0.03


def _table_distance(checker: CollisionChecker, q: npt.NDArray[np.float64]) -> float:
    """Smallest distance (m) from the robot to the table at `q` (no margins)."""
    geom, gdata = checker.geom, pin.GeometryData(checker.geom)
    names = [g.name for g in geom.geometryObjects]
    pin.updateGeometryPlacements(checker.model, checker.data, geom, gdata, q)
    return min(
        pin.computeDistance(geom, gdata, k).min_distance
        for k, cp in enumerate(geom.collisionPairs)
        if "table" in (names[cp.first], names[cp.second])
    )


def test_free_motions_keep_the_wider_margin_from_the_table_off_the_pregrasp(
    any_flip: Flip,
) -> None:
    """Transits are not servoed and the table may stand 2 cm off its nominal pose: once the
    hand is 5 cm from its pre-grasp (where it has to be near the table), the robot keeps the
    free motions' margin from the table (a straight joint motion home once swept a fingertip
    10 mm past the table's near edge, and the displaced table caught it)."""
    flip = any_flip
    p, plan, m = flip.problem, flip.plan, flip.problem.model
    data = m.createData()
    margin = p.config.transit_margin_m
    assert margin >= 0.02
    tables = [p.placement_checkers.at(T) for T in flip.search.placements]
    checked = 0
    for i, part in enumerate(plan.parts):
        if part.kind != "transit":
            continue
        to_grasp = i + 1 < len(plan.parts) and plan.parts[i + 1].kind == "approach"
        hand = plan.parts[i + 1 if to_grasp else i - 1].gripper
        pin.framesForwardKinematics(
            m, data, plan.trajectory.evaluate(m, part.t_end_s if to_grasp else part.t_start_s).q
        )
        pregrasp = data.oMf[p.gripper_frames[hand]].translation.copy()
        checker = tables[flip.placement_at(part.t_start_s)]
        for t in np.arange(part.t_start_s, part.t_end_s, DT_S):
            q = plan.trajectory.evaluate(m, float(t)).q
            pin.framesForwardKinematics(m, data, q)
            if np.linalg.norm(data.oMf[p.gripper_frames[hand]].translation - pregrasp) < 0.05:
                continue
            checked += 1
            d = _table_distance(checker, q)
            assert d >= margin - 1e-3, f"{d * 1e3:.1f} mm from the table at t = {t:.2f}"
    assert checked > 100


def test_a_gripper_holds_the_box_from_each_placement_to_the_next(any_flip: Flip) -> None:
    flip = any_flip
    p, plan, m = flip.problem, flip.plan, flip.problem.model
    data = m.createData()
    lifts = [part for part in plan.parts if part.kind == "lift"]
    places = [part for part in plan.parts if part.kind == "place"]
    assert len(lifts) == len(places) == len(flip.search.placements) - 1
    for k, (lift, place) in enumerate(zip(lifts, places, strict=True)):
        assert (lift.gripper, lift.handle) == (place.gripper, place.handle)
        ends = ((flip.search.placements[k], lift.t_start_s), (flip.search.placements[k + 1],
                                                              place.t_end_s))  # fmt: skip
        for T_placed, t in ends:
            pin.framesForwardKinematics(m, data, plan.trajectory.evaluate(m, t).q)
            T_box = _box_in_hand(p, data, lift)
            grasp = pin.log6(pin.SE3(T_placed).actInv(pin.SE3(T_box))).vector
            assert np.max(np.abs(grasp)) < 1e-4, (k, t)
        # from the lift to the place the box moves with the hand, without jumps
        previous = None
        for t in np.arange(lift.t_start_s, place.t_end_s, DT_S):
            pin.framesForwardKinematics(m, data, plan.trajectory.evaluate(m, float(t)).q)
            T_box = _box_in_hand(p, data, lift)
            if previous is not None:
                assert np.linalg.norm(T_box[:3, 3] - previous[:3, 3]) < 0.05
            previous = T_box
    task = load_scenario(flip.scenario).task
    assert isinstance(task, BoxFlipTask)
    goal = task.surface.pose.matrix() @ task.goal_in_surface.matrix()
    position, angle = _pose_error(flip.search.placements[-1], goal)
    assert position < 1e-9 and angle < 1e-9
    start = flip.search.placements[0]
    assert goal[:3, 2] @ start[:3, 2] == pytest.approx(-1.0, abs=1e-6)  # upside down


def test_the_place_keeps_servo_room_in_every_arm_and_torso_joint(any_flip: Flip) -> None:
    """Where the controller servoes the box on the table (every place part, from the
    pre-placement on) the arm and torso joints keep `servo_margin_rad` (at least 0.1 rad) from
    the robot's limits: the half turn ends with the wrist at its bound, from where the servo
    could not turn the slipped box back. The transfer down to the pre-placement brings them
    there without a jump (the module's first test checks every sample's continuity)."""
    flip = any_flip
    p, plan, m = flip.problem, flip.plan, flip.problem.model
    margin = p.config.servo_margin_rad
    assert margin >= 0.1
    limits = JointBounds.from_model(m)  # the robot's
    names = {m.joints[j].idx_q: m.names[j] for j in range(2, m.njoints)}
    servo = limits.q_index[[names[int(i)].startswith(("arm", "torso")) for i in limits.q_index]]
    lower, upper = m.lowerPositionLimit[servo], m.upperPositionLimit[servo]
    wrists = [k for k, i in enumerate(servo) if names[int(i)].endswith("_7_joint")]

    def room(t: float) -> npt.NDArray[np.float64]:
        q = plan.trajectory.evaluate(m, t).q[servo]
        return np.minimum(q - lower, upper - q)

    places = [i for i, part in enumerate(plan.parts) if part.kind == "place"]
    for i in places:
        place, down = plan.parts[i], plan.parts[i - 1]
        assert down.kind == "transfer"
        times = np.arange(place.t_start_s, place.t_end_s + 1e-9, DT_S)
        worst = min(float(room(float(t)).min()) for t in [*times, place.t_end_s])
        assert worst >= margin - 1e-6, f"{worst:.4f} rad of room on the place"
        assert float(room(down.t_end_s).min()) >= margin - 1e-6
    if len(places) == 1:  # one hand: the turn leaves a wrist at its bound
        down = plan.parts[places[0] - 1]
        assert float(room(down.t_start_s)[wrists].min()) < 0.01


def test_the_same_seed_gives_the_same_plan(any_flip: Flip) -> None:
    flip = any_flip
    again = search_box_flip(flip.problem, SEED).result
    assert isinstance(again, PlannedPath)
    assert again.parts == flip.plan.parts
    np.testing.assert_array_equal(again.trajectory.times_s, flip.plan.trajectory.times_s)
    np.testing.assert_array_equal(again.trajectory.q, flip.plan.trajectory.q)
    np.testing.assert_array_equal(again.trajectory.v, flip.plan.trajectory.v)


def test_plan_scenario_and_the_component_plan_a_box_flip(flip: Flip) -> None:
    scenario = load_scenario(SCENARIO)
    assert {s.name for s in scenario_graph(scenario).states.values()} == set(
        flip.problem.graph.states
    )
    result = plan_scenario(scenario, SEED)
    assert isinstance(result, PlannedPath)
    np.testing.assert_array_equal(result.trajectory.q, flip.plan.trajectory.q)
    component = PlannerComponent(PlannerComponentConfig())
    text = SCENARIO.read_text(encoding="utf-8")
    header = Header(stamp_ns=5_000_000, seq=1, source="fsm")
    answer = component.respond(
        PlanRequest(header=header, request_id=3, scenario_toml=text, seed=SEED, goal=())
    )
    assert isinstance(answer, Plan), answer
    assert [p.kind for p in answer.parts] == [p.kind for p in flip.plan.parts]
    np.testing.assert_array_equal(trajectory_from_msg(answer.trajectory).q, flip.plan.trajectory.q)
    refused = component.respond(PlanRequest(header=header, request_id=4, scenario_toml=text,
                                            seed=SEED, goal=("h1",)))  # fmt: skip
    assert isinstance(refused, PlanFailed) and refused.subject == "goal"
    assert "['placed']" in refused.reason and "['h1']" in refused.reason


def test_the_placed_goal_ends_the_plan_with_the_retreat(flip: Flip) -> None:
    text = SCENARIO.read_text(encoding="utf-8")
    header = Header(stamp_ns=5_000_000, seq=1, source="fsm")
    shorter = PlannerComponent(PlannerComponentConfig()).respond(
        PlanRequest(header=header, request_id=5, scenario_toml=text, seed=SEED, goal=("placed",))
    )
    assert isinstance(shorter, Plan), shorter
    full = [(p.kind, p.t_start_s, p.t_end_s) for p in flip.plan.parts]
    assert [(p.kind, p.t_start_s, p.t_end_s) for p in shorter.parts] == full[:-1]
    assert shorter.parts[-1].kind == "retreat"
    m = flip.problem.model
    stay = trajectory_from_msg(shorter.trajectory)
    np.testing.assert_array_equal(  # the same motion up to the retreat's end, then nothing
        stay.evaluate(m, stay.duration_s).q,
        flip.plan.trajectory.evaluate(m, shorter.parts[-1].t_end_s).q,
    )


def test_the_posture_pull_moves_along_the_constraints_towards_the_posture(flip: Flip) -> None:
    """What the path continuation relies on: from a configuration on the constraints, the
    pulled projection stays on them (and in the limits) and comes nearer the posture."""
    p, m = flip.problem, flip.problem.model
    held = next(part for part in flip.plan.parts if part.kind == "transfer")
    q = flip.plan.trajectory.evaluate(m, held.t_start_s).q
    data = m.createData()
    pin.framesForwardKinematics(m, data, q)
    T_hand = data.oMf[p.gripper_frames[held.gripper]].homogeneous
    cs = ConstraintSet(m, (*p.balance, hand_at(p, held.gripper, T_hand)))
    assert cs.error(q) < 1e-6
    config = replace(p.config.projector, posture_iterations=5)
    out = project(cs, q, p.moving_v, p.bounds, config, p.q_start)
    assert out.converged and cs.error(out.q) < 1e-8 and p.bounds.contains(out.q)
    before = np.linalg.norm(pin.difference(m, p.q_start, q))
    after = np.linalg.norm(pin.difference(m, p.q_start, out.q))
    assert after < before - 1e-3


def _tags_in_view(
    T_world_camera: npt.NDArray[np.float64],
    T_world_object: npt.NDArray[np.float64],
    tags: tuple[Tag, ...],
    camera: CameraSettings,
    margin_px: float = 5.0,
) -> int:
    """How many of an object's tags the head camera sees whole and from their front.

    Occlusion (by a hand) is not modelled: the servo's vision copes with a hidden tag as long
    as one stays in view, and the scenario puts tags where the hands do not go.
    """
    fx, fy, cx, cy = camera.intrinsics()
    T_camera_world = np.linalg.inv(T_world_camera)
    seen = 0
    for tag in tags:
        T_camera_tag = T_camera_world @ T_world_object @ tag.pose.matrix()
        h = tag.size_m / 2
        corners = np.array([[-h, -h, 0, 1], [h, -h, 0, 1], [h, h, 0, 1], [-h, h, 0, 1]])
        p = (T_camera_tag @ corners.T)[:3]
        facing = T_camera_tag[:3, 2] @ -T_camera_tag[:3, 3] > 0.0  # the face looks at us
        if not facing or np.any(p[2] < 0.05):
            continue
        u, v = fx * p[0] / p[2] + cx, fy * p[1] / p[2] + cy
        inside_u = np.all((u >= margin_px) & (u <= camera.width_px - 1 - margin_px))
        inside_v = np.all((v >= margin_px) & (v <= camera.height_px - 1 - margin_px))
        seen += bool(inside_u and inside_v)
    return seen


def test_the_tags_a_servoed_part_measures_stay_in_the_head_cameras_view(any_flip: Flip) -> None:
    """Approach parts measure the gripper on the box (their tags), place parts the box on the
    table: at every 20 ms of those parts at least one tag of each is whole in the nominal head
    image."""
    flip = any_flip
    p, plan, m = flip.problem, flip.plan, flip.problem.model
    scenario = load_scenario(flip.scenario)
    task = scenario.task
    assert isinstance(task, BoxFlipTask)
    data = m.createData()
    T_table = task.surface.pose.matrix()
    gripper_tags = {t.link: t.tags for t in scenario.robot.tagged_links}
    fewest: dict[tuple[str, str], int] = {}
    for part in (q for q in plan.parts if q.kind in ("approach", "place")):
        for t in np.arange(part.t_start_s, part.t_end_s + 1e-9, DT_S):
            pin.framesForwardKinematics(m, data, plan.trajectory.evaluate(m, float(t)).q)
            T_camera = data.oMf[p.camera_frame_id].homogeneous
            held = part.kind == "place"
            T_box = (
                _box_in_hand(p, data, part)
                if held
                else flip.search.placements[flip.placement_at(float(t))]
            )
            seen = {"box": _tags_in_view(T_camera, T_box, task.box.tags, scenario.camera)}
            if held:
                seen["table"] = _tags_in_view(T_camera, T_table, task.surface.tags, scenario.camera)
            else:
                link = f"gripper_{part.gripper}_base_link"
                T_link = data.oMf[m.getFrameId(link)].homogeneous
                seen["gripper"] = _tags_in_view(
                    T_camera, T_link, gripper_tags[link], scenario.camera
                )
            for what, n in seen.items():
                key = (part.kind, what)
                fewest[key] = min(fewest.get(key, n), n)
    assert set(fewest) == {
        ("approach", "box"),
        ("approach", "gripper"),
        ("place", "box"),
        ("place", "table"),
    }
    assert min(fewest.values()) >= 1, fewest
