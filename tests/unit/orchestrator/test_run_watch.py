"""The launcher's watch names the component that stopped answering."""

from __future__ import annotations

from bus_schemas import Header, StepTrace, encode
from orchestrator.launch import RunWatch


def _trace(component: str, now_ns: int) -> tuple[str, bytes]:
    topic = f"{component}/step_trace"
    return topic, encode(StepTrace(Header(now_ns, 0, component), now_ns))


def test_a_stall_names_the_component_whose_last_step_is_oldest() -> None:
    watch = RunWatch()
    for component, now_ns in (("sim", 5_000_000), ("controller", 0), ("sim", 10_000_000)):
        watch.on_trace(*_trace(component, now_ns))
    watch.on_trace(*_trace("planner", 0))  # steps only on requests: never the laggard
    assert not watch.check_stall(timeout_s=60.0)
    watch.last_progress -= 61.0
    assert watch.check_stall(timeout_s=60.0)
    assert watch.stalled.startswith("controller stopped answering")
    assert watch.last_tick_ns() == {"sim": 10_000_000, "controller": 0, "planner": 0}
