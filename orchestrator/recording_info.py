"""``python -m orchestrator info RUN.mcap``: what a recording holds."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

from components.recorder.reader import McapLog


@dataclass
class TopicInfo:
    """What one topic of a recording holds."""

    schema: str
    count: int = 0
    bytes: int = 0
    first_stamp_ns: int | None = None
    last_stamp_ns: int = 0
    missing: int = 0
    _next_seq: int = 0

    def add(self, stamp_ns: int, seq: int, size: int) -> None:
        self.count += 1
        self.bytes += size
        if self.first_stamp_ns is None:
            self.first_stamp_ns = stamp_ns
        self.last_stamp_ns = max(self.last_stamp_ns, stamp_ns)
        if seq > self._next_seq:
            self.missing += seq - self._next_seq
        self._next_seq = max(self._next_seq, seq + 1)


@dataclass
class RecordingInfo:
    """Per-topic figures and the wall-clock span of a recording."""

    path: Path
    complete: bool
    truncation: str
    metadata: dict[str, dict[str, str]]
    topics: dict[str, TopicInfo] = field(default_factory=dict)
    log_span_ns: tuple[int, int] = (0, 0)

    @property
    def total_missing(self) -> int:
        return sum(t.missing for t in self.topics.values())

    @property
    def total_messages(self) -> int:
        return sum(t.count for t in self.topics.values())


def describe(path: Path) -> RecordingInfo:
    """Read a recording once and gather its figures (works on truncated files too)."""
    log = McapLog(path)
    topics: dict[str, TopicInfo] = defaultdict(lambda: TopicInfo(schema=""))
    first_log, last_log = None, 0
    for m in log.iter_messages():
        info = topics[m.topic]
        info.schema = m.schema or "(undecodable)"
        info.add(m.publish_time_ns, m.sequence, len(m.payload))
        first_log = m.log_time_ns if first_log is None else first_log
        last_log = max(last_log, m.log_time_ns)
    return RecordingInfo(
        path,
        log.state.complete,
        log.state.truncation,
        log.metadata,
        dict(topics),
        (first_log or 0, last_log),
    )


def format_info(info: RecordingInfo) -> str:
    """A human-readable report."""
    status = "complete" if info.complete else f"TRUNCATED (read up to: {info.truncation})"
    lines = [f"recording {info.path}: {status}"]
    run = info.metadata.get("run", {})
    for key in sorted(run):
        value = run[key] if len(run[key]) <= 80 else run[key][:77] + "..."
        lines.append(f"  {key}: {value}")
    lines.append(
        f"{'topic':36} {'schema':30} {'count':>7} {'missing':>7} {'MB':>8} "
        f"{'sim time span (s)':>19}"
    )
    for topic in sorted(info.topics):
        t = info.topics[topic]
        span = f"{(t.first_stamp_ns or 0) / 1e9:8.3f} – {t.last_stamp_ns / 1e9:8.3f}"
        lines.append(
            f"{topic:36} {t.schema:30} {t.count:>7} {t.missing:>7} {t.bytes / 1e6:>8.3f} {span:>19}"
        )
    wall = (info.log_span_ns[1] - info.log_span_ns[0]) / 1e9
    lines.append(
        f"total: {info.total_messages} messages on {len(info.topics)} topics, "
        f"{info.total_missing} missing (sequence gaps), {wall:.2f} s of wall time"
    )
    return "\n".join(lines)
