"""Every message type: round trips, canonical bytes, reference-msgpack readability, errors."""

from __future__ import annotations

import msgpack
import msgspec
import numpy as np
import pytest

import bus_schemas as bs
from bus_schemas.golden_files import golden_paths, to_json
from bus_schemas.samples import SAMPLES

TAGS = sorted(SAMPLES)


def test_every_message_type_has_a_sample() -> None:
    assert set(SAMPLES) == set(bs.MESSAGE_TYPES)


@pytest.mark.parametrize("tag", TAGS)
def test_round_trip_and_canonical_bytes(tag: str) -> None:
    message = SAMPLES[tag]()
    payload = bs.encode(message)
    decoded = bs.decode(payload, key="k")
    assert decoded == message
    assert bs.encode(decoded) == payload


@pytest.mark.parametrize("tag", TAGS)
def test_payload_is_plain_msgpack_with_its_tag(tag: str) -> None:
    raw = msgpack.unpackb(bs.encode(SAMPLES[tag]()), raw=False)
    assert raw["type"] == tag
    assert raw["header"]["source"] == "sample"


@pytest.mark.parametrize("tag", TAGS)
def test_golden_sample_still_decodes(tag: str) -> None:
    bin_path, json_path = golden_paths(tag)
    message = bs.decode(bin_path.read_bytes(), key="golden")
    assert to_json(message) == json_path.read_bytes()


@pytest.mark.parametrize("tag", TAGS)
def test_every_schema_exports_json_schema(tag: str) -> None:
    schema = msgspec.json.decode(bs.json_schema(tag))
    assert schema["title"] == tag
    assert "$defs" in schema


@pytest.mark.parametrize(
    "dtype", ["<f8", "<f4", "<i8", "<i4", "<i2", "<u8", "<u4", "<u2", "|u1", "|i1", "|b1"]
)
def test_ndarray_of_each_dtype_round_trips(dtype: str) -> None:
    rng = np.random.default_rng(0)
    array = (rng.normal(size=(3, 5, 2)) * 100).astype(dtype)
    wrapped = bs.from_numpy(array)
    back = msgspec.msgpack.decode(msgspec.msgpack.encode(wrapped), type=bs.NDArray)
    np.testing.assert_array_equal(back.to_numpy(), array)
    assert back.to_numpy().dtype == np.dtype(dtype)


def test_big_endian_input_travels_little_endian() -> None:
    array = np.arange(4, dtype=">f8")
    wrapped = bs.from_numpy(array)
    assert wrapped.dtype == "<f8"
    np.testing.assert_array_equal(wrapped.to_numpy(), array)


def test_ndarray_with_wrong_byte_count_is_rejected() -> None:
    raw = msgspec.msgpack.decode(bs.encode(SAMPLES["vision.CameraImage/1"]()))
    raw["pixels"]["data"] = raw["pixels"]["data"][:-1]
    with pytest.raises(bs.SchemaError, match="needs 24 bytes, got 23"):
        bs.decode(msgspec.msgpack.encode(raw), key="mm/r/sim/image")


def _joint_state_payload() -> dict[str, object]:
    return msgspec.msgpack.decode(bs.encode(SAMPLES["control.JointState/1"]()))


@pytest.mark.parametrize(
    ("mutate", "match"),
    [
        (lambda d: d.pop("names"), "field 'names'.*missing required field"),
        (lambda d: d.update(extra=1), "field 'extra'.*unknown field"),
        (lambda d: d.update(positions_rad="x"), "field 'positions_rad'.*Expected `array`"),
        (lambda d: d["header"].pop("seq"), "field 'header.seq'"),
        (lambda d: d.update(type="control.JointState/2"), "unknown schema or version"),
        (lambda d: d.pop("type"), "not a message"),
    ],
    ids=["missing", "extra", "wrong_type", "missing_nested", "wrong_version", "no_tag"],
)
def test_malformed_payload_names_key_schema_and_field(mutate, match: str) -> None:
    payload = _joint_state_payload()
    mutate(payload)
    with pytest.raises(bs.SchemaError, match=match) as info:
        bs.decode(msgspec.msgpack.encode(payload), key="mm/r1/sim/joint_state")
    assert "mm/r1/sim/joint_state" in str(info.value)


@pytest.mark.parametrize("seed", range(20))
def test_random_and_truncated_bytes_raise_schema_error(seed: int) -> None:
    rng = np.random.default_rng(seed)
    garbage = rng.integers(0, 256, size=int(rng.integers(1, 64)), dtype=np.uint8).tobytes()
    good = bs.encode(SAMPLES[TAGS[seed % len(TAGS)]]())
    for payload in (garbage, good[: int(rng.integers(1, len(good)))]):
        with pytest.raises(bs.SchemaError):
            bs.decode(payload, key="k")


def test_expected_type_is_enforced() -> None:
    payload = bs.encode(SAMPLES["runtime.Event/1"]())
    with pytest.raises(bs.SchemaError, match=r"expected control\.JointState/1"):
        bs.decode(payload, key="k", expected=bs.JointState)


def test_topics_map_to_known_types() -> None:
    assert bs.types_of("sim/joint_state") == (bs.JointState,)
    assert bs.types_of("controller/step_trace") == (bs.StepTrace,)
    with pytest.raises(bs.UnknownTopic, match="sim/nope"):
        bs.types_of("sim/nope")
    key = bs.key_of("mm", "r42", "sim/joint_state")
    assert key == "mm/r42/sim/joint_state"
    assert bs.topic_of("mm", "r42", key) == "sim/joint_state"


def test_numpy_scalars_encode_as_the_python_scalars_they_are() -> None:
    import numpy as np

    h = bs.Header(stamp_ns=1, seq=0, source="s")
    with_numpy = bs.JointState(
        header=h,
        names=("a",),
        positions_rad=(np.float64(0.5),),
        velocities_rad_s=(np.float32(0.25),),  # pyright: ignore[reportArgumentType]  # numpy on purpose
    )
    plain = bs.JointState(header=h, names=("a",), positions_rad=(0.5,), velocities_rad_s=(0.25,))
    assert bs.encode(with_numpy) == bs.encode(plain)
