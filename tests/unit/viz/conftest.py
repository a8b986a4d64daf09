"""One synthetic recording and its `view --save` conversion, shared by the viewer's tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from components.viz.synthetic import SyntheticRun, write_synthetic_recording
from orchestrator.__main__ import main

SCENARIO = Path(__file__).parents[3] / "scenarios" / "deburring.toml"
RUN = SyntheticRun(duration_s=2.0, joint_hz=200.0, image_hz=10.0)


@pytest.fixture(scope="session")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("viz") / "run.mcap"
    write_synthetic_recording(SCENARIO, path, RUN)
    return path


@pytest.fixture(scope="session")
def rrd_path(recording: Path) -> Path:
    out = recording.with_name("run.rrd")
    assert main(["view", str(recording), "--save", str(out)]) == 0
    return out
