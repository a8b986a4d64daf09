"""The field walker of divergences and the ``--set`` overrides."""

from __future__ import annotations

import msgspec
import numpy as np
import pytest

from bus_schemas import CameraImage, Header, JointCommand, encode, from_numpy
from bus_schemas.samples import SAMPLES
from components.runtime.replay_config import ReplayError, apply_overrides, parse_value
from components.runtime.replay_diff import FieldDiff, first_difference


def cmd(v: tuple[float, ...], names: tuple[str, ...] = ("a", "b")) -> bytes:
    return encode(JointCommand(header=Header(stamp_ns=5, seq=1, source="controller"),
                               names=names, velocities_rad_s=v))  # fmt: skip


def test_equal_payloads_have_no_difference() -> None:
    assert first_difference(cmd((1.0, 2.0)), cmd((1.0, 2.0))) is None


def test_the_first_differing_field_with_both_values() -> None:
    assert first_difference(cmd((1.0, 2.0)), cmd((1.0, 2.5))) == FieldDiff(
        "velocities_rad_s[1]", 2.0, 2.5
    )
    assert first_difference(cmd((1.0,)), cmd((1.0, 2.0))) == FieldDiff(
        "velocities_rad_s[1]", "(absent)", 2.0
    )
    names = first_difference(cmd((1.0,), ("a",)), cmd((1.0,), ("b",)))
    assert names is not None and names.path == "names[0]"


def test_atol_applies_to_floats_only() -> None:
    assert first_difference(cmd((1.0, 2.0)), cmd((1.0, 2.0 + 1e-9)), atol=1e-6) is None
    assert first_difference(cmd((1.0, 2.0)), cmd((1.0, 2.1)), atol=1e-6) is not None
    assert first_difference(cmd((1.0,), ("a",)), cmd((1.0,), ("b",)), atol=1.0) is not None


def test_arrays_are_compared_element_wise() -> None:
    sample = SAMPLES["vision.CameraImage/1"]()
    assert isinstance(sample, CameraImage) and sample.pixels is not None
    pixels = sample.pixels.to_numpy().copy()
    changed = pixels.copy()
    changed.flat[7] ^= 1
    a = encode(sample)
    b = encode(msgspec.structs.replace(sample, pixels=from_numpy(changed)))
    diff = first_difference(a, b)
    where = np.unravel_index(7, pixels.shape)
    assert diff is not None and diff.path == f"pixels[{','.join(map(str, where))}]"
    assert (diff.recorded, diff.new) == (int(pixels.flat[7]), int(changed.flat[7]))


def test_overrides_parse_json_and_reach_into_tables() -> None:
    config = {"gain": 2.0, "limits": {"v": 1.0}, "name": "x"}
    out = apply_overrides(config, ["gain=3.0", "limits.v=0.5", "limits.w=[1, 2]", "name=y z"])
    assert out == {"gain": 3.0, "limits": {"v": 0.5, "w": [1, 2]}, "name": "y z"}
    assert config["limits"] == {"v": 1.0}  # the recorded config is not touched
    assert parse_value("true") is True and parse_value("fast") == "fast"
    with pytest.raises(ReplayError, match="expected key=value"):
        apply_overrides(config, ["gain"])
    with pytest.raises(ReplayError, match=r"'gain' is 2\.0, not a table"):
        apply_overrides(config, ["gain.x=1"])
