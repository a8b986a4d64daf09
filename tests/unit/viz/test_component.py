"""The live viz component: the same sink, fed one message per step."""

from __future__ import annotations

from pathlib import Path

from components.recorder.reader import McapLog
from components.runtime.contract import validate_spec
from components.viz import summarise_rrd
from components.viz.component import Viz, VizConfig, topic_of
from components.viz.synthetic import SyntheticRun, write_synthetic_recording

SCENARIO = Path(__file__).parents[3] / "scenarios" / "deburring.toml"


def test_live_component_writes_what_the_recording_holds(tmp_path):
    mcap = tmp_path / "run.mcap"
    write_synthetic_recording(SCENARIO, mcap, SyntheticRun(duration_s=0.5))
    out = tmp_path / "live.rrd"
    viz = Viz(VizConfig(scenario=str(SCENARIO), mode="save", save_path=str(out)))
    validate_spec(viz.spec)
    assert viz.spec.outputs == {} and all(i.policy == "async" for i in viz.spec.inputs.values())
    state = viz.initial_state(0)
    steps = 0
    for recorded in McapLog(mcap).iter_messages():
        if recorded.topic not in viz.spec.inputs:
            continue
        message = recorded.decode()
        assert topic_of(message) == recorded.topic
        state, outputs = viz.step(state, [message], message.header.stamp_ns)
        assert outputs == []
        steps += 1
    viz.sink.flush()
    viz.sink.stream.disconnect()
    assert steps > 400
    summary = summarise_rrd(out)
    assert summary["world/robot/arm_7_link"].rows == 11  # 0.5 s at 20 Hz, both ends
    assert summary["errors/base/level_0/linear_m"].rows == 101
    assert summary["world/camera/head/image"].rows == 6
