"""The recorder process: subscribes to everything of a run and writes one MCAP file."""

from __future__ import annotations

import json
import logging
import signal
import threading
import time
from collections.abc import Mapping
from pathlib import Path

from components.recorder.mcap_writer import RecordingWriter
from components.runtime.bus import Bus, BusConfig, SampleQueue

log = logging.getLogger(__name__)
NAME = "recorder"
QUIET_S = 0.3
MAX_DRAIN_S = 5.0
# Idle wait between looks at the FIFO: it holds 65,536 samples, so nothing is lost while the
# recorder sleeps; at 0.5 ms the idle recorder used 8 % of a core, at 5 ms 1 %.
IDLE_S = 0.005


class Recorder:
    """Records every key under the run's namespace until stopped (SIGTERM/SIGINT)."""

    def __init__(self, bus_config: BusConfig, out: Path, metadata: Mapping[str, str]) -> None:
        self.bus_config = bus_config
        self.out = out
        self.metadata = dict(metadata)
        self._stop = threading.Event()

    def request_stop(self, *_: object) -> None:
        self._stop.set()

    def run(self) -> int:
        signal.signal(signal.SIGTERM, self.request_stop)
        signal.signal(signal.SIGINT, self.request_stop)
        self.out.parent.mkdir(parents=True, exist_ok=True)
        writer = RecordingWriter(self.out, metadata=self.metadata)
        bus = Bus(self.bus_config)
        try:
            samples = bus.subscribe_queue("**")
            bus.declare_alive(NAME)
            while not self._stop.is_set():
                if not self._drain(writer, samples):
                    time.sleep(IDLE_S)
                writer.maybe_flush()
            self._drain_until_quiet(writer, samples)
        finally:
            bus.close()
            counts = {
                "counts": dict(writer.audit.counts),
                "missing": writer.audit.total_gaps(),
                "undecodable": writer.undecodable,
            }
            writer.close({"audit": json.dumps(counts, sort_keys=True)})
        log.info("recording %s closed\n%s", self.out, writer.audit.report())
        return 0

    def _drain(self, writer: RecordingWriter, samples: SampleQueue, limit: int = 10_000) -> int:
        """Write what is waiting (at most `limit`, so flushes keep their time bound)."""
        return samples.drain(writer.write_received, limit)

    def _drain_until_quiet(self, writer: RecordingWriter, samples: SampleQueue) -> None:
        """After the stop request, keep writing until nothing has come for QUIET_S: the last
        messages of components that just exited may still be on their way."""
        quiet_since = time.monotonic()
        deadline = quiet_since + MAX_DRAIN_S
        while time.monotonic() < deadline and time.monotonic() - quiet_since < QUIET_S:
            if self._drain(writer, samples):
                quiet_since = time.monotonic()
            else:
                time.sleep(0.001)
