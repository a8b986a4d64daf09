"""A faster chunk builder for the MCAP writer: one struct.pack per message record.

The stock `ChunkBuilder.add_message` of mcap 1.6 builds each record with seven small writes
and a seek; at 100,000 messages/s that is most of the recorder's time. The bytes written are
identical (same record layout, same message index); the official reader is the judge, and the
recorder's tests read every file back with it. Pinned to mcap >=1.6,<1.7 (pyproject).
"""

from __future__ import annotations

import struct
from typing import Final

from mcap._chunk_builder import ChunkBuilder
from mcap.records import Message, MessageIndex, Opcode
from mcap.writer import Writer

# opcode, record length, channel id, sequence, log time, publish time
_MESSAGE_HEADER: Final = struct.Struct("<BQHIQQ")
_HEADER_AFTER_LENGTH: Final = 2 + 4 + 8 + 8


class FastChunkBuilder(ChunkBuilder):
    """`ChunkBuilder` with a one-write `add_message`."""

    def add_message(self, message: Message) -> None:
        log_time = message.log_time
        if self.num_messages == 0:
            self.message_start_time = log_time
        elif log_time < self.message_start_time:
            self.message_start_time = log_time
        self.message_end_time = max(self.message_end_time, log_time)
        index = self.message_indices.get(message.channel_id)
        if index is None:
            index = self.message_indices[message.channel_id] = MessageIndex(
                channel_id=message.channel_id, records=[]
            )
        buffer = self.record_writer._buffer
        index.records.append((log_time, buffer.tell()))
        self.num_messages += 1
        data = message.data
        buffer.write(_MESSAGE_HEADER.pack(Opcode.MESSAGE, _HEADER_AFTER_LENGTH + len(data),
                                          message.channel_id, message.sequence, log_time,
                                          message.publish_time))  # fmt: skip
        buffer.write(data)


def install_fast_chunk_builder(writer: Writer) -> None:
    """Replace a fresh writer's chunk builder (before any message is added)."""
    attribute = "_Writer__chunk_builder"
    if getattr(writer, attribute, None) is None:
        return  # chunking disabled: nothing to speed up
    setattr(writer, attribute, FastChunkBuilder())
