"""Keep the CPUs out of deep idle states while a run goes (Linux PM QoS, `/dev/cpu_dma_latency`).

In lockstep every tick is a chain of wake-ups (sim -> controller -> sim, each through Zenoh's
threads). A CPU that went idle in between takes long to wake: on this 2-core VM (cpuidle
driver `haltpoll`) a plain Zenoh round trip between two idle processes measured 250-320 µs,
and 53-57 µs with the request below held. The kernel honours the request only while the file
stays open, so it is undone when the run (or the process) ends. Where the file is missing or
not writable (no root), the run goes on without it.
"""

from __future__ import annotations

import logging
import os
import struct
from pathlib import Path
from types import TracebackType

log = logging.getLogger(__name__)
PM_QOS_FILE = Path("/dev/cpu_dma_latency")


class CpuWakeLatency:
    """Context manager: while inside, ask the kernel for CPU wake-up latency ≤ `max_us`.

    Attributes:
        active: Whether the request is held (False when the file is missing or read-only).
    """

    def __init__(self, max_us: int = 0, path: Path = PM_QOS_FILE) -> None:
        self.max_us = max_us
        self.path = path
        self.active = False
        self._fd: int | None = None

    def hold(self) -> None:
        """Make the request (nothing if it is held already or cannot be made)."""
        if self._fd is not None:
            return
        try:
            fd = os.open(self.path, os.O_WRONLY)
        except OSError as exc:
            log.info("CPU wake-up latency request not made (%s): %s", self.path, exc.strerror)
            return
        try:
            os.write(fd, struct.pack("=i", self.max_us))  # the kernel reads a native s32
        except OSError as exc:
            os.close(fd)
            log.info("CPU wake-up latency request refused (%s): %s", self.path, exc.strerror)
            return
        self._fd, self.active = fd, True

    def release(self) -> None:
        """Withdraw the request (closing the file is what withdraws it)."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd, self.active = None, False

    def __enter__(self) -> CpuWakeLatency:
        self.hold()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.release()
