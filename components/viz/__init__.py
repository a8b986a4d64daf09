"""Visualisation in Rerun: the one package that imports rerun (STYLE §5.19).

`RerunSink` turns bus messages into Rerun logs on the simulation-time timeline; it serves a
live run (the ``viz`` component, `components.viz.component.Viz`) and a recording
(`from_recording`, behind ``python -m orchestrator view RUN.mcap``) with the same code.
"""

from components.viz.blueprint import default_blueprint
from components.viz.options import SinkOptions, VizError
from components.viz.recording import ConversionStats, find_scenario, from_recording, open_stream
from components.viz.rrd_summary import EntitySummary, summarise_rrd
from components.viz.sink import RerunSink

__all__ = [
    "ConversionStats",
    "EntitySummary",
    "RerunSink",
    "SinkOptions",
    "VizError",
    "default_blueprint",
    "find_scenario",
    "from_recording",
    "open_stream",
    "summarise_rrd",
]
