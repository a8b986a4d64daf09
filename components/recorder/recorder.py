"""The recorder process: subscribes to everything of a run and writes one MCAP file."""

from __future__ import annotations

import json
import logging
import queue
import signal
import threading
import time
from collections.abc import Mapping
from pathlib import Path

from components.recorder.mcap_writer import RecordingWriter
from components.runtime.bus import Bus, BusConfig

log = logging.getLogger(__name__)
NAME = "recorder"


class Recorder:
    """Records every key under the run's namespace until stopped (SIGTERM/SIGINT)."""

    def __init__(self, bus_config: BusConfig, out: Path, metadata: Mapping[str, str]) -> None:
        self.bus_config = bus_config
        self.out = out
        self.metadata = dict(metadata)
        self._samples: queue.SimpleQueue[tuple[str, bytes, int]] = queue.SimpleQueue()
        self._stop = threading.Event()

    def request_stop(self, *_: object) -> None:
        self._stop.set()

    def _on_sample(self, topic: str, payload: bytes) -> None:
        self._samples.put((topic, payload, time.time_ns()))

    def run(self) -> int:
        signal.signal(signal.SIGTERM, self.request_stop)
        signal.signal(signal.SIGINT, self.request_stop)
        self.out.parent.mkdir(parents=True, exist_ok=True)
        writer = RecordingWriter(self.out, metadata=self.metadata)
        bus = Bus(self.bus_config)
        try:
            bus.subscribe("**", self._on_sample)
            bus.declare_alive(NAME)
            while not self._stop.is_set():
                self._drain(writer, timeout=0.02)
                writer.maybe_flush()
            self._drain(writer, timeout=0.0)
        finally:
            bus.close()
            self._drain(writer, timeout=0.0)
            counts = {
                "counts": dict(writer.audit.counts),
                "missing": writer.audit.total_gaps(),
                "undecodable": writer.undecodable,
            }
            writer.close({"audit": json.dumps(counts, sort_keys=True)})
        log.info("recording %s closed\n%s", self.out, writer.audit.report())
        return 0

    def _drain(self, writer: RecordingWriter, timeout: float) -> None:
        try:
            item = self._samples.get(timeout=timeout) if timeout > 0 else self._samples.get_nowait()
        except queue.Empty:
            return
        while True:
            writer.write(*item)
            try:
                item = self._samples.get_nowait()
            except queue.Empty:
                return
