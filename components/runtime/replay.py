"""Replay (DESIGN §5, STYLE §5.2): swap one component against a recording and compare.

The component is built from the *current* code with the config the recording's metadata
gives it (plus ``--set`` overrides) and the run's seed. Each step's inbox is rebuilt from the
component's recorded step traces; the same `Stepper` as the live runner numbers the outputs,
so each output is compared with the recorded one of the same (key, seq). The swapped
component runs in this process, or (``live=True``) as a real process on Zenoh fed by a player
in lockstep (`components.runtime.replay_live`).

Example:
    report = replay_recording(Path("run.mcap"), "controller", ReplayOptions(sets=("gain=3",)))
    print(format_report(report))
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final, cast

import msgspec

from bus_schemas import (
    MESSAGE_TYPES,
    Message,
    SchemaError,
    StepTrace,
    decode,
    tag_of,
)
from bus_schemas.codec import ENCODER
from components.recorder.reader import McapLog, RecordingError
from components.runtime.contract import Component, ComponentError
from components.runtime.loader import build_component
from components.runtime.replay_compare import Comparison
from components.runtime.replay_config import (
    ProcessRecord,
    ReplayError,
    apply_overrides,
    parse_run_record,
)
from components.runtime.replay_read import Record
from components.runtime.replay_report import ReplayReport
from components.runtime.replay_stream import (
    NewOutput,
    ReadyStep,
    ReplayStream,
    StepExecutor,
    Topics,
)
from components.runtime.replay_writer import ReplayWriter
from components.runtime.seeding import component_seed
from components.runtime.stepping import Stepper, StepResult


@dataclass(frozen=True)
class ReplayOptions:
    """How to replay.

    Attributes:
        sets: ``key=value`` config overrides (JSON values, dotted keys for nested tables).
        atol: Absolute tolerance for float comparisons (0: bit-exact).
        out: Write a new recording with the swapped component's outputs here.
        live: Run the component as a real process on Zenoh instead of in this process.
        step_timeout_s: Live only: how long one step may take before giving up (s).
        until_ns: Replay only the steps of ticks at or before this simulation time (ns);
            the outputs of later steps are not checked. None: the whole recording.
    """

    sets: tuple[str, ...] = ()
    atol: float = 0.0
    out: Path | None = None
    live: bool = False
    step_timeout_s: float = 60.0
    until_ns: int | None = None


# The codec's decoder, called without `decode`'s wrapper on the replay's hot path; a payload
# it refuses goes through `decode` again, which raises the SchemaError naming the field.
_DECODER: Final[msgspec.msgpack.Decoder[Message]] = msgspec.msgpack.Decoder(Message)
_DECODE_ERRORS: Final = (msgspec.ValidationError, msgspec.DecodeError, UnicodeDecodeError)
# NewOutput(...) runs the NamedTuple's Python-level __new__; tuple's own is 2-3 times faster
_TUPLE: Final[type[tuple[Any, ...]]] = tuple
_new_output: Final = cast(
    "Callable[[type[NewOutput], tuple[str, str, bytes, int, int]], NewOutput]", _TUPLE.__new__
)


class InProcessExecutor:
    """Runs the component's steps in this process, with the live runner's `Stepper`."""

    def __init__(self, component: Component[Any], seed: int) -> None:
        self.stepper = Stepper(component)
        self.state = component.initial_state(seed)
        self._tags: dict[type[Any], str] = {StepTrace: tag_of(StepTrace)}

    def run_steps(self, steps: Sequence[ReadyStep]) -> Iterator[list[NewOutput]]:
        """Run each step in turn: decode its recorded inbox, step, encode what it produced
        (at once: a later step must not see, or change, what an earlier one published)."""
        for step in steps:
            result = self.stepper.run(self.state, _decoded(step.inbox), step.trace.now_ns)
            self.state = result.state
            yield self._encode(result)

    def _encode(self, result: StepResult) -> list[NewOutput]:
        tags, encode_, new = self._tags, ENCODER.encode, _new_output
        outputs: list[NewOutput] = []
        for topic, msg in (*result.published, (self.stepper.trace_topic, result.trace)):
            tag = tags.get(type(msg)) or tags.setdefault(type(msg), tag_of(type(msg)))
            header = msg.header
            outputs.append(new(NewOutput, (topic, tag, encode_(msg), header.stamp_ns, header.seq)))
        return outputs


def _decoded(inbox: Sequence[Record]) -> list[tuple[str, Message]]:
    try:
        return [(r[0], _DECODER.decode(r[5])) for r in inbox]
    except _DECODE_ERRORS:
        return [(r[0], _decode_input(r)) for r in inbox]


def _decode_input(r: Record) -> Message:
    try:
        return decode(r[5], key=r[0])
    except SchemaError as exc:
        raise ReplayError(f"cannot decode an input of the recording: {exc}") from None


def open_log(path: Path) -> McapLog:
    """Open a recording. Raises ReplayError if it is not a readable recording."""
    try:
        return McapLog(Path(path))
    except RecordingError as exc:
        raise ReplayError(str(exc)) from None


def resolve_process(log: McapLog, name: str, sets: Sequence[str]) -> tuple[ProcessRecord, int]:
    """The recorded process entry with the overrides applied, and the component's seed."""
    run = parse_run_record(log.run_metadata(), str(log.path))
    entry = run.process(name)
    config = apply_overrides(entry.config, sets)
    record = ProcessRecord(entry.name, entry.component, config, entry.replay)
    return record, component_seed(run.seed, name)


def build_swapped(record: ProcessRecord) -> Component[Any]:
    """Build the component from the current code. Raises ReplayError."""
    try:
        component = build_component(record.component, record.config)
    except ComponentError as exc:
        raise ReplayError(f"cannot build {record.name!r} ({record.component}): {exc}") from None
    if component.spec.name != record.name:
        raise ReplayError(
            f"{record.component} names itself {component.spec.name!r}, but the recording's "
            f"process is {record.name!r}"
        )
    return component


def topics_of(component: Component[Any]) -> Topics:
    spec = component.spec
    return Topics(spec.name, frozenset(spec.inputs), frozenset(spec.outputs))


def check_recording(log: McapLog, topics: Topics) -> None:
    """Refuse a recording this replay cannot use, naming the reason.

    Raises:
        ReplayError: No step traces of the component; or a channel of its topics with a
            schema (version) this code does not know.
    """
    channels = list(log.state.channels.values())
    if topics.trace not in {topic for topic, _ in channels}:
        traced = sorted({t.rsplit("/", 1)[0] for t, _ in channels if t.endswith("/step_trace")})
        raise ReplayError(
            f"{log.path}: no step traces of {topics.name!r} (no {topics.trace!r} channel), so "
            f"its inboxes cannot be rebuilt; components with step traces: "
            f"{', '.join(traced) or '(none)'}"
        )
    relevant = topics.inputs | topics.replaced
    for topic, tag in channels:
        if topic in relevant and tag not in MESSAGE_TYPES and tag not in ("", "unknown"):
            raise ReplayError(
                f"{log.path}: key {topic!r} holds messages of schema {tag!r}, which this code "
                f"does not know (known versions: "
                f"{sorted(t for t in MESSAGE_TYPES if t.split('/')[0] == tag.split('/')[0])})"
            )


def replay_component(
    log: McapLog,
    component: Component[Any],
    executor: StepExecutor,
    *,
    atol: float = 0.0,
    writer: ReplayWriter | None = None,
    until_ns: int | None = None,
) -> tuple[Comparison, ReplayStream]:
    """The replay pass for a built component and an executor (lower level than
    `replay_recording`; benchmarks and tests use it to wrap the component)."""
    topics = topics_of(component)
    check_recording(log, topics)
    comparison = Comparison(atol=atol)
    stream = ReplayStream(log, topics, executor, comparison, writer, until_ns)
    stream.run()
    return comparison, stream


def replay_recording(path: Path, name: str, options: ReplayOptions | None = None) -> ReplayReport:
    """Replay process `name` of a recording; see the module docstring.

    Raises:
        ReplayError: The replay cannot run (bad or unsuitable recording, unknown component,
            bad override, a live process that failed). The message says why.
    """
    opts = options or ReplayOptions()
    log = open_log(path)
    record, seed = resolve_process(log, name, opts.sets)
    component = build_swapped(record)
    check_recording(log, topics_of(component))
    notes: list[str] = []
    if record.replay == "substitute":
        notes.append(f"{name} is marked replay = 'substitute': it may not reproduce its outputs")
    if opts.sets:
        notes.append(f"config overrides: {', '.join(opts.sets)}")
    if opts.until_ns is not None:
        notes.append(f"replayed up to {opts.until_ns / 1e9:.3f} s of simulation time (--until)")
    writer = _writer(log, record, opts) if opts.out is not None else None
    started = time.monotonic()
    try:
        if opts.live:
            from components.runtime.replay_live import LiveExecutor

            with LiveExecutor(record, log, component, opts.step_timeout_s) as live:
                comparison, stream = _run(log, component, live, opts, writer)
        else:
            executor = InProcessExecutor(component, seed)
            comparison, stream = _run(log, component, executor, opts, writer)
    finally:
        if writer is not None:
            writer.close(_replay_metadata(record, opts))
    return ReplayReport(
        recording=log.path,
        name=name,
        component=record.component,
        mode="live" if opts.live else "in-process",
        steps=stream.outcome.steps,
        traces=stream.outcome.traces,
        comparison=comparison,
        truncation=log.state.truncation or ("" if log.state.complete else "no footer"),
        stalled=stream.outcome.stalled,
        out=opts.out,
        notes=tuple(notes),
        wall_s=time.monotonic() - started,
        until_ns=opts.until_ns,
    )


def _run(
    log: McapLog,
    component: Component[Any],
    executor: StepExecutor,
    opts: ReplayOptions,
    writer: ReplayWriter | None,
) -> tuple[Comparison, ReplayStream]:
    return replay_component(
        log, component, executor, atol=opts.atol, writer=writer, until_ns=opts.until_ns
    )


def _writer(log: McapLog, record: ProcessRecord, opts: ReplayOptions) -> ReplayWriter:
    assert opts.out is not None
    if opts.out.resolve() == log.path.resolve():
        raise ReplayError(f"--out {opts.out} would overwrite the recording being replayed")
    return ReplayWriter(opts.out, log.metadata)


def _replay_metadata(record: ProcessRecord, opts: ReplayOptions) -> dict[str, str]:
    return {
        "swapped": record.name,
        "component": record.component,
        "config": json.dumps(dict(record.config), sort_keys=True),
        "sets": json.dumps(list(opts.sets)),
        "mode": "live" if opts.live else "in-process",
        "atol": repr(opts.atol),
    }
