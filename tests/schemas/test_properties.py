"""Hypothesis round trips over bounded random messages."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

import bus_schemas as bs

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
headers = st.builds(
    bs.Header,
    stamp_ns=st.integers(0, 2**63 - 1),
    seq=st.integers(0, 2**32),
    source=st.sampled_from(["sim", "controller", "vision", "fsm", "planner"]),
)
names = st.lists(st.text(min_size=1, max_size=12), max_size=12).map(tuple)


@given(
    st.builds(
        bs.JointState,
        header=headers,
        names=names,
        positions_rad=st.lists(finite, max_size=12).map(tuple),
        velocities_rad_s=st.lists(finite, max_size=12).map(tuple),
        base_odometry=st.none() | st.builds(bs.Pose2D, x_m=finite, y_m=finite, yaw_rad=finite),
        base_linear_m_s=finite,
    )
)
def test_joint_state_round_trip(message: bs.JointState) -> None:
    payload = bs.encode(message)
    assert bs.decode(payload) == message
    assert bs.encode(bs.decode(payload)) == payload


corners = st.lists(st.tuples(finite, finite), min_size=4, max_size=4).map(tuple)
detections = st.builds(
    bs.TagDetection, tag_id=st.integers(0, 586), corners_px=corners, decision_margin=finite
)


@given(
    st.builds(
        bs.TagDetections,
        header=headers,
        camera=st.just("head"),
        detections=st.lists(detections, max_size=8).map(tuple),
        unknown_ids=st.lists(st.integers(0, 586), max_size=3).map(tuple),
    )
)
def test_tag_detections_round_trip(message: bs.TagDetections) -> None:
    assert bs.decode(bs.encode(message)) == message


@given(
    st.builds(
        bs.Event,
        header=headers,
        kind=st.text(max_size=20),
        message=st.text(max_size=50),
        values=st.dictionaries(st.text(max_size=8), finite, max_size=5),
    )
)
def test_event_with_dict_is_canonical(message: bs.Event) -> None:
    payload = bs.encode(message)
    assert bs.decode(payload) == message
    reordered = bs.Event(
        header=message.header,
        kind=message.kind,
        message=message.message,
        values=dict(reversed(list(message.values.items()))),
    )
    assert bs.encode(reordered) == payload
