"""The live ``viz`` component: every message it hears goes through a `RerunSink`.

A sink with side effects: `step` writes to a Rerun recording stream (a spawned viewer, a
viewer's gRPC server or an ``.rrd`` file). This is the one component allowed to do so, because
nothing reads its outputs (it has none) and its state (the sim time of the last flush) does not
depend on the viewer. Inputs are ``async``: the viewer never holds back the system.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Final, Literal

import rerun as rr

from bus_schemas import TOPICS, Event, Fault, Message, Plan, PlanFailed
from components.runtime.contract import ComponentError, ComponentSpec, InputSpec
from components.scenario.for_component import scenario_for
from components.viz.blueprint import default_blueprint
from components.viz.options import SinkOptions
from components.viz.recording import APPLICATION_ID
from components.viz.sink import RerunSink

SHOWN: Final = (
    "sim/joint_state",
    "sim/ground_truth",
    "sim/image",
    "sim/faults",
    "vision/tag_detections",
    "vision/object_poses",
    "planner/plan",
    "controller/task_errors",
    "fsm/state",
)
_TOPIC_OF_TYPE: Final = {t: topic for topic in SHOWN for t in TOPICS[topic]}


@dataclass(frozen=True)
class VizConfig:
    """Attributes:
    scenario: Scenario file (objects, tool frames); empty draws the robot only.
    mode: ``spawn`` a viewer, ``connect`` to one at `url`, ``save`` to `save_path`, or ``off``.
    url: gRPC URL of a running viewer (``connect``), e.g. ``rerun+http://127.0.0.1:9876/proxy``.
    save_path: ``.rrd`` file (``save``).
    log_sources: Components whose ``<component>/event`` and ``/fault`` are shown.
    images, image_every, jpeg_quality, robot_hz: as in `SinkOptions`.
    flush_period_s: Buffered transforms and scalars are sent at least this often (sim time).
    """

    scenario: str = ""
    mode: Literal["spawn", "connect", "save", "off"] = "spawn"
    url: str = ""
    save_path: str = ""
    log_sources: tuple[str, ...] = ("sim", "vision", "controller", "fsm", "planner")
    images: bool = True
    image_every: int = 1
    jpeg_quality: int | None = 75
    robot_hz: float = 20.0
    flush_period_s: float = 0.1


def topic_of(message: Message) -> str:
    """The topic a message of the viewer's inputs came on (events and faults: by source)."""
    if isinstance(message, Event):
        return f"{message.header.source}/event"
    if isinstance(message, Fault):
        return f"{message.header.source}/fault"
    if isinstance(message, (Plan, PlanFailed)):
        return "planner/plan"
    return _TOPIC_OF_TYPE.get(type(message), "")


def _open(config: VizConfig) -> rr.RecordingStream:
    stream = rr.RecordingStream(APPLICATION_ID, default_enabled=config.mode != "off")
    if config.mode == "spawn":
        stream.spawn(default_blueprint=default_blueprint())
    elif config.mode == "connect":
        stream.connect_grpc(config.url or None, default_blueprint=default_blueprint())
    elif config.mode == "save":
        if not config.save_path:
            raise ComponentError("viz: mode 'save' needs save_path")
        stream.save(config.save_path, default_blueprint=default_blueprint())
    return stream


class Viz:
    """Shows a live run in Rerun; no outputs; one step per message (event-driven)."""

    Config = VizConfig

    def __init__(self, config: VizConfig) -> None:
        scenario = scenario_for("viz", config.scenario) if config.scenario else None
        options = SinkOptions(images=config.images, image_every=config.image_every,
                              jpeg_quality=config.jpeg_quality, robot_hz=config.robot_hz,
                              batch_rows=64)  # fmt: skip
        self.config = config
        self.flush_period_ns = round(config.flush_period_s * 1e9)
        self.sink = RerunSink(_open(config), scenario, options)
        inputs = {topic: InputSpec("async") for topic in SHOWN}
        for source in config.log_sources:
            inputs[f"{source}/event"] = InputSpec("async")
            inputs[f"{source}/fault"] = InputSpec("async")
        self.spec = ComponentSpec(name="viz", inputs=inputs, outputs={}, period_ns=0)

    def initial_state(self, seed: int) -> int:
        """The state: sim time (ns) of the last flush to the viewer."""
        del seed
        return -1

    def step(self, state: int, inbox: Sequence[Message], now_ns: int) -> tuple[int, list[Message]]:
        for message in inbox:
            topic = topic_of(message)
            if topic:
                self.sink.handle(topic, message)
        if state < 0 or now_ns - state >= self.flush_period_ns:
            self.sink.flush()
            state = now_ns
        return state, []
