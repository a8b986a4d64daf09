"""Every process runs Zenoh on one thread (`bus.ONE_THREAD_RUNTIME`), unless its user set
ZENOH_RUNTIME: checked on the threads of real processes with a live link between two sessions."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import pytest

from orchestrator.launcher import free_port

pytestmark = pytest.mark.integration

# Two sessions of one process linked over loopback exchange a sample; the process then prints
# the names of its threads (Zenoh's runtimes name theirs "<runtime>-<n>": app, tx, rx, ...).
_PROBE = textwrap.dedent(
    """
    import json, os, sys
    from components.runtime.bus import Bus, BusConfig
    endpoint = sys.argv[1]
    a = Bus(BusConfig(run_id="rt", listen=(endpoint,)))
    b = Bus(BusConfig(run_id="rt", connect=(endpoint,)))
    queue = b.topic_queue("x")
    publish = a.publisher("x")
    while queue.try_take() is None:
        publish(b"ping")
    names = sorted(
        open(f"/proc/self/task/{t}/comm").read().strip() for t in os.listdir("/proc/self/task")
    )
    print(json.dumps(names))
    b.close()
    a.close()
    """
)


def zenoh_threads(env_runtime: str | None) -> set[str]:
    """The runtime names of the Zenoh threads of a probe process (``app``, ``tx``, ...)."""
    env = {k: v for k, v in os.environ.items() if k != "ZENOH_RUNTIME"}
    if env_runtime is not None:
        env["ZENOH_RUNTIME"] = env_runtime
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    out = subprocess.run(
        [sys.executable, "-c", _PROBE, endpoint],
        env=env, capture_output=True, text=True, timeout=60, check=True,
    )  # fmt: skip
    names: list[str] = json.loads(out.stdout)
    return {n.rsplit("-", 1)[0] for n in names if n.rsplit("-", 1)[-1].isdigit()}


def test_a_process_runs_zenoh_on_the_application_runtime_alone() -> None:
    assert zenoh_threads(None) == {"app"}


def test_a_runtime_set_by_the_user_is_kept() -> None:
    # Zenoh's own defaults: each runtime has threads of its own once a link is up.
    threads = zenoh_threads("(app: (worker_threads: 1))")
    assert {"app", "rx", "tx"} <= threads
