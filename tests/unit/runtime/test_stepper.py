"""The stepper: runtime-owned sequence numbers, declared outputs only, step traces."""

from __future__ import annotations

import pytest

from bus_schemas import Event, Header, JointState
from components.demo import PController, PointMassSim
from components.demo.p_controller import PControllerConfig
from components.demo.point_mass import PointMassConfig
from components.runtime import ComponentError, Stepper, build_component, component_seed


def js(stamp: int, seq: int, q: float) -> JointState:
    return JointState(
        header=Header(stamp_ns=stamp, seq=seq, source="sim"),
        names=("j",),
        positions_rad=(q,),
        velocities_rad_s=(0.0,),
    )


def test_outputs_get_runtime_seq_source_and_a_trace() -> None:
    stepper = Stepper(PController(PControllerConfig()))
    state = None
    for k in range(3):
        result = stepper.run(state, [("sim/joint_state", js(k, k, 0.0))], now_ns=k)
        ((topic, cmd),) = result.published
        assert topic == "controller/command"
        assert (cmd.header.seq, cmd.header.source, cmd.header.stamp_ns) == (k, "controller", k)
        assert [(r.key, r.seq) for r in result.trace.consumed] == [("sim/joint_state", k)]
        assert [(r.key, r.seq) for r in result.trace.produced] == [("controller/command", k)]
        assert result.trace.header.seq == k


def test_an_undeclared_output_is_an_error() -> None:
    class Leaky(PController):
        def step(self, state, inbox, now_ns):  # type: ignore[override]
            return state, [Event(header=Header(stamp_ns=now_ns, seq=0, source=""), kind="x")]

    with pytest.raises(ComponentError, match="Event is not declared"):
        Stepper(Leaky(PControllerConfig())).run(None, [], 0)


def test_same_seed_same_outputs_and_seeds_differ_per_component() -> None:
    sim = PointMassSim(PointMassConfig(noise_rad=0.01))
    runs = []
    for _ in range(2):
        stepper, state = Stepper(sim), sim.initial_state(component_seed(3, "sim"))
        outs = []
        for k in range(5):
            result = stepper.run(state, [], k)
            state = result.state
            outs.append(result.published)
        runs.append(outs)
    assert runs[0] == runs[1]
    assert component_seed(3, "sim") != component_seed(3, "vision")
    assert component_seed(3, "sim") != component_seed(4, "sim")


def test_bad_config_names_the_field() -> None:
    with pytest.raises(ComponentError, match="gain_per_s"):
        build_component("components.demo:PController", {"gain_per_s": "fast"})
    with pytest.raises(ComponentError, match="cannot import"):
        build_component("components.nope:Thing")


def test_a_non_message_output_is_an_error_after_messages_too() -> None:
    class Sloppy(PController):
        def step(self, state, inbox, now_ns):  # type: ignore[override]
            state, outputs = super().step(state, inbox, now_ns)
            return state, [*outputs, *(["oops"] if now_ns else [])]

    stepper = Stepper(Sloppy(PControllerConfig()))
    stepper.run(None, [("sim/joint_state", js(0, 0, 0.0))], now_ns=0)  # learns the topic
    with pytest.raises(ComponentError, match="non-message 'oops'"):
        stepper.run(None, [("sim/joint_state", js(1, 1, 0.0))], now_ns=1)
