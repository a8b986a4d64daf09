"""The CPU wake-up latency request: made while held, withdrawn after, harmless where missing."""

from __future__ import annotations

import os
import struct
from pathlib import Path

import pytest

from orchestrator.cpu_latency import PM_QOS_FILE, CpuWakeLatency


def test_the_request_is_written_as_a_native_int32_and_released(tmp_path: Path) -> None:
    target = tmp_path / "qos"
    target.write_bytes(b"")
    request = CpuWakeLatency(7, path=target)
    with request:
        assert request.active
        assert struct.unpack("=i", target.read_bytes()) == (7,)
    assert not request.active


def test_a_missing_file_leaves_the_run_without_it(tmp_path: Path) -> None:
    with CpuWakeLatency(0, path=tmp_path / "absent") as missing:
        assert not missing.active


@pytest.mark.skipif(not os.access(PM_QOS_FILE, os.W_OK), reason="needs a writable PM QoS file")
def test_the_kernel_holds_the_request_only_while_the_file_is_open() -> None:
    def current_us() -> int:
        return struct.unpack("=i", PM_QOS_FILE.read_bytes()[:4])[0]

    before = current_us()
    with CpuWakeLatency(0) as request:
        assert request.active and current_us() == 0
    assert current_us() == before
