"""The replay's comparison and read-ahead: the byte fast path counts exactly what the field
walk would, whichever side arrives first; divergences keep their key, seq, stamp and field."""

from __future__ import annotations

from bus_schemas import Header, JointCommand, encode
from components.recorder.reader import RecordedMessage
from components.runtime.replay_compare import Comparison, NewOutput
from components.runtime.replay_read import _runs_of  # pyright: ignore[reportPrivateUsage]

TOPIC = "controller/command"


def cmd(seq: int, velocity: float) -> bytes:
    return encode(
        JointCommand(
            header=Header(stamp_ns=10 * seq, seq=seq, source="controller"),
            names=("j",),
            velocities_rad_s=(velocity,),
        )
    )


def out(seq: int, payload: bytes) -> NewOutput:
    return NewOutput(TOPIC, "control.JointCommand/1", payload, 10 * seq, seq)


def test_equal_bytes_are_identical_whichever_side_comes_first() -> None:
    c = Comparison()
    c.expect(0, [(TOPIC, 0)])
    c.add_recorded(TOPIC, 0, cmd(0, 1.0), 0)  # recorded first
    c.add_new_outputs(0, [out(0, cmd(0, 1.0))])
    c.expect(1, [(TOPIC, 1)])
    c.add_new_outputs(1, [out(1, cmd(1, 1.0))])  # replayed first
    c.add_recorded(TOPIC, 1, cmd(1, 1.0), 10)
    c.finish(2)
    assert c.identical == {TOPIC: 2} and not c.differing and not c.unverified
    assert c.is_identical and not c.waiting


def test_the_first_divergence_is_the_earliest_step_with_its_field() -> None:
    c = Comparison()
    c.add_new_outputs(3, [out(3, cmd(3, 2.5))])
    c.add_recorded(TOPIC, 3, cmd(3, 2.0), 30)
    c.add_recorded(TOPIC, 1, cmd(1, 1.0), 10)  # an earlier step, read later
    c.add_new_outputs(1, [out(1, cmd(1, 1.5))])
    c.finish(4)
    assert c.differing == {TOPIC: 2}
    assert c.first is not None
    assert (c.first.key, c.first.seq, c.first.stamp_ns, c.first.step) == (TOPIC, 1, 10, 1)
    assert (c.first.path, c.first.recorded, c.first.new) == ("velocities_rad_s[0]", 1.0, 1.5)


def test_differing_bytes_within_atol_are_identical() -> None:
    c = Comparison(atol=1e-6)
    c.add_recorded(TOPIC, 0, cmd(0, 1.0), 0)
    c.add_new_outputs(0, [out(0, cmd(0, 1.0 + 1e-9))])
    c.add_new_outputs(1, [out(1, cmd(1, 1.0 + 1e-9))])
    c.add_recorded(TOPIC, 1, cmd(1, 1.0), 10)
    c.finish(2)
    assert c.identical == {TOPIC: 2} and c.is_identical


def test_add_new_and_add_new_outputs_agree_on_positions() -> None:
    one, batch = Comparison(), Comparison()
    for c in (one, batch):
        c.add_recorded(TOPIC, 0, cmd(0, 1.0), 0)
        c.add_recorded(TOPIC, 1, cmd(1, 1.0), 0)
    one.add_new(0, 0, TOPIC, 0, cmd(0, 1.0), 0)
    one.add_new(0, 1, TOPIC, 1, cmd(1, 9.0), 10)
    batch.add_new_outputs(0, [out(0, cmd(0, 1.0)), out(1, cmd(1, 9.0))])
    assert one.first == batch.first and one.identical == batch.identical


def message(seq: int, size: int) -> RecordedMessage:
    return RecordedMessage(TOPIC, "", seq, seq, seq, b"x" * size)


def test_read_ahead_keeps_order_and_bounds_runs_by_count_and_bytes() -> None:
    small = [message(i, 10) for i in range(600)]
    runs = list(_runs_of(iter(small), most=256))
    assert [len(r) for r in runs] == [256, 256, 88]
    assert [RecordedMessage(*m) for r in runs for m in r] == small
    big = [message(i, 400_000) for i in range(5)]
    assert [len(r) for r in _runs_of(iter(big), most_bytes=1 << 20)] == [3, 2]
    assert list(_runs_of(iter([]))) == []
