"""The recorder (one MCAP file per run) and our reader of such files, complete or truncated."""

from components.recorder.mcap_writer import RecordingWriter
from components.recorder.reader import McapLog, RecordedMessage

__all__ = ["McapLog", "RecordedMessage", "RecordingWriter"]
