"""A recording (MCAP) through the sink: to an ``.rrd`` file or a spawned viewer."""

from __future__ import annotations

import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import rerun as rr

from bus_schemas import PlanRequest, SchemaError
from components.recorder.reader import McapLog, RecordingError
from components.scenario import Scenario, ScenarioError, load_scenario, parse_scenario
from components.viz.blueprint import default_blueprint
from components.viz.options import SinkOptions, VizError
from components.viz.sink import RerunSink

APPLICATION_ID = "mobile_manip"


@dataclass
class ConversionStats:
    """What a conversion did: messages logged per topic, undecodable ones, seconds taken."""

    counts: dict[str, int] = field(default_factory=dict)
    rejected: int = 0
    seconds: float = 0.0
    scenario: str = ""


def find_scenario(log: McapLog, path: Path | None = None) -> Scenario | None:
    """The run's scenario: `path` if given, else the plan request's text, else the run
    metadata's ``scenario`` (a path). None if none is found.

    Raises:
        VizError: If a scenario is found but does not load.
    """
    try:
        if path is not None:
            return load_scenario(path)
        for recorded in log.iter_messages(["fsm/plan_request"]):
            msg = recorded.decode()
            if isinstance(msg, PlanRequest):
                return parse_scenario(tomllib.loads(msg.scenario_toml), f"{log.path}:plan_request")
        named = log.run_metadata().get("scenario", "")
        if named and Path(named).is_file():
            return load_scenario(named)
    except (ScenarioError, SchemaError, tomllib.TOMLDecodeError) as exc:
        raise VizError(f"{log.path}: the run's scenario does not load: {exc}") from exc
    return None


def open_stream(
    recording_id: str, *, save: Path | None = None, spawn: bool = False
) -> rr.RecordingStream:
    """A recording stream that saves to `save`, or spawns a viewer (one of the two)."""
    stream = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id)
    if save is not None:
        save.parent.mkdir(parents=True, exist_ok=True)
        stream.save(save, default_blueprint=default_blueprint())
    elif spawn:
        stream.spawn(default_blueprint=default_blueprint())
    else:
        raise VizError("open_stream needs a file to save to or spawn=True")
    return stream


def from_recording(
    path: Path,
    options: SinkOptions | None = None,
    *,
    save: Path | None = None,
    spawn: bool = False,
    scenario: Path | None = None,
) -> ConversionStats:
    """Feed every message of a recording, in file order, through a `RerunSink`.

    Args:
        path: The MCAP recording (a truncated one is read up to its last complete chunk).
        options: Sink options.
        save: Write an ``.rrd`` file here.
        spawn: Otherwise, spawn a Rerun viewer and stream to it.
        scenario: Scenario file to use instead of the one found in the recording.

    Raises:
        VizError: If the recording or its scenario cannot be read.
    """
    start = time.perf_counter()
    try:
        log = McapLog(Path(path))
    except RecordingError as exc:
        raise VizError(str(exc)) from exc
    found = find_scenario(log, scenario)
    run_id = log.run_metadata().get("run_id", Path(path).stem)
    stream = open_stream(run_id, save=save, spawn=spawn)
    sink = RerunSink(stream, found, options)
    stats = ConversionStats(scenario=found.name if found else "")
    shown = [topic for topic in log.topics() if sink.shows(topic)]
    for recorded in log.iter_messages(shown):  # the others are neither copied nor decoded
        try:
            message = recorded.decode()
        except SchemaError:
            stats.rejected += 1
            continue
        sink.handle(recorded.topic, message)
    sink.flush()
    stream.disconnect()
    stats.counts = dict(sink.counts)
    stats.seconds = time.perf_counter() - start
    return stats
