"""Replay and determinism on a REAL run of the whole system (one hole).

One recording is made once for the module; every process of the launch graph is replayed
against it from the current code (in-process, and live for some), a controller gain change is
reported where it first changes a command, and a second launch with the same seed gives the
same payloads on every key.
"""

from __future__ import annotations

import secrets
from pathlib import Path

import pytest

from bus_schemas import TaskErrors, decode
from components.recorder.reader import McapLog
from components.runtime.replay import ReplayOptions, replay_recording
from components.runtime.replay_determinism import compare_recordings
from components.runtime.replay_report import format_report
from components.scenario import load_scenario
from orchestrator.graph import DEFAULT_GRAPH, load_graph
from orchestrator.launch import LaunchOptions, launch, process_configs
from orchestrator.launcher import Launcher, RunPlan
from tests.e2e.test_deburring_run import REDUCED  # one hole, the camera's 640x480

pytestmark = [pytest.mark.e2e, pytest.mark.sim]

SCENARIO = Path("scenarios/deburring.toml")
SEED = 1
PROCESSES = tuple(load_graph(DEFAULT_GRAPH).names())
# The sim's replay re-runs PhysX and the renderer (~4.5 ms per tick here): it is replayed over
# the base motion, the first servoed approach and the insertion (contacts included), not the
# whole run, to keep this module within its time budget. Whole runs replay identically too
# (`python -m orchestrator replay RUN.mcap --swap sim`).
# Up to 20.02 s: the frame taken at 20 s is published 4 ticks later (`image_delay_ticks`), by
# the last replayed step.
UNTIL_NS = {"sim": 20_020_000_000}


def reduced_run(out: Path) -> Path:
    launch(LaunchOptions(scenario=SCENARIO, seed=SEED, out=out, sets=REDUCED, wall_timeout_s=400))
    return out / "run.mcap"


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One reduced run (whatever its task outcome: replay must reproduce it either way)."""
    path = reduced_run(tmp_path_factory.mktemp("replay-real-run"))
    log = McapLog(path)
    assert log.state.complete, log.state.truncation
    return path


def first_measured_tick(path: Path) -> tuple[int, int]:
    """(seq, stamp) of the first TaskErrors with a measured (vision) task: the first tick
    whose command depends on the edge task's gain."""
    for m in McapLog(path).iter_messages(["controller/task_errors"]):
        errors = decode(m.payload, expected=TaskErrors)
        assert isinstance(errors, TaskErrors)
        if any(t.measured for t in errors.tasks):
            return errors.header.seq, errors.header.stamp_ns
    raise AssertionError("the run never ran the measured (vision) task")


def test_the_launch_graph_is_what_this_module_replays() -> None:
    assert set(PROCESSES) == {"sim", "vision", "planner", "controller", "fsm"}


@pytest.mark.parametrize("name", PROCESSES)
def test_every_process_replays_identically_in_process(recording: Path, name: str) -> None:
    until_ns = UNTIL_NS.get(name)
    report = replay_recording(recording, name, ReplayOptions(until_ns=until_ns))
    assert report.identical and report.exit_code == 0, format_report(report)
    if until_ns is None:
        assert report.steps == report.traces > 0
    else:
        period_ns = load_scenario(SCENARIO).timing.control_period_ns  # ticks 0, P, ... until
        assert report.steps == until_ns // period_ns + 1, format_report(report)
    c = report.comparison
    assert not c.unverified, format_report(report)
    assert c.identical[f"{name}/step_trace"] == report.steps


@pytest.mark.parametrize("name", ["controller", "fsm"])
def test_live_replay_is_identical(recording: Path, name: str) -> None:
    report = replay_recording(recording, name, ReplayOptions(live=True, step_timeout_s=30))
    assert report.identical and report.exit_code == 0, format_report(report)
    assert report.steps == report.traces > 0 and not report.comparison.unverified


def test_a_gain_change_is_reported_at_the_first_command_it_changes(recording: Path) -> None:
    seq, stamp_ns = first_measured_tick(recording)
    options = ReplayOptions(sets=("gains.edge=4.0",), until_ns=stamp_ns + 500_000_000)
    report = replay_recording(recording, "controller", options)
    first = report.comparison.first
    assert report.exit_code == 1 and first is not None, format_report(report)
    assert (first.key, first.seq, first.stamp_ns) == ("controller/command", seq, stamp_ns)
    assert report.comparison.identical["controller/command"] == seq  # all before: identical
    assert not report.comparison.differing["controller/task_errors"]  # errors: recorded inputs


def test_a_second_launch_with_the_same_seed_is_identical_on_every_key(
    recording: Path, tmp_path: Path
) -> None:
    again = reduced_run(tmp_path)
    result = compare_recordings(recording, again)
    assert result.identical, result.describe()
    for key in ("sim/joint_state", "sim/image", "sim/faults", "vision/object_poses",
                "planner/plan", "controller/command", "fsm/state"):  # fmt: skip
        assert result.compared.get(key, 0) > 0, (key, result.describe())


# What the run seed acts on (DESIGN §4.3: randomness from (run seed, component name)): the
# simulator's sampled faults (localisation, drill offset, encoder offsets, image noise) and the
# FSM's plan request (the planner seed). Each must differ from the first message on.
SEEDED_FROM_THE_START = ("sim/faults", "sim/joint_state", "fsm/plan_request")


def short_run(out: Path, seed: int, seconds: float) -> Path:
    """The launch graph as real processes for `seconds` of simulated time (they stop there)."""
    graph = load_graph(DEFAULT_GRAPH)
    opts = LaunchOptions(scenario=SCENARIO, seed=seed, out=out, sets=REDUCED)
    plan = RunPlan(graph=graph, run_id=f"t{secrets.token_hex(4)}", out_dir=out, seed=seed,
                   config_overrides=process_configs(graph, opts),
                   metadata={"scenario": SCENARIO.read_text(), "scenario_path": str(SCENARIO)},
                   until_ns=int(seconds * 1e9))  # fmt: skip
    with Launcher(plan) as launcher:
        codes = launcher.wait_exit(["sim", "controller", "fsm"], timeout_s=300)
    assert codes == {"sim": 0, "controller": 0, "fsm": 0}, codes
    return out / "run.mcap"


def test_another_seed_differs_where_the_seed_acts(recording: Path, tmp_path: Path) -> None:
    other = short_run(tmp_path, SEED + 1, seconds=2.0)
    result = compare_recordings(recording, other, horizon_ns=1_500_000_000)
    first = {d.key: d for d in result.differences}
    for key in SEEDED_FROM_THE_START:
        assert key in first and first[key].index == 0, (key, result.describe())
    assert "sim/image" in first, result.describe()  # image noise (and the robot's view)
