"""The default layout: the 3D scene, the head camera, the task errors, the FSM and the logs."""

from __future__ import annotations

from collections.abc import Sequence

import rerun.blueprint as rrb

from components.viz.columns import TIMELINE


def _error_views(
    tasks: Sequence[tuple[str, bool]], servo_range_s: tuple[float, float] | None
) -> list[rrb.TimeSeriesView]:
    """One plot per task, measured (visually servoed) tasks first: their errors are mm while
    posture errors are tenths of a rad, so a shared plot would flatten the servoing."""
    ordered = sorted(tasks, key=lambda t: (not t[1], t[0]))
    views = [
        _plot(f"{name} (servoed)", f"errors/{name}", servo_range_s)
        if measured
        else _plot(name, f"errors/{name}")
        for name, measured in ordered
    ]
    return views or [_plot("task errors", "errors")]


def _plot(name: str, origin: str, range_s: tuple[float, float] | None = None) -> rrb.TimeSeriesView:
    """A time series plot of the whole run (not a window around the time cursor), shown
    from `range_s[0]` to `range_s[1]` (sim time, s) if given."""
    inf = rrb.TimeRangeBoundary.infinite()
    shown = rrb.TimeRange(start=inf, end=inf)
    if range_s is not None:
        start, end = (rrb.TimeRangeBoundary.absolute(seconds=t) for t in range_s)
        shown = rrb.TimeRange(start=start, end=end)
    return rrb.TimeSeriesView(
        name=name,
        origin=origin,
        time_ranges=[rrb.VisibleTimeRange(TIMELINE, start=inf, end=inf)],
        axis_x=rrb.TimeAxis(view_range=shown),
    )


def default_blueprint(
    camera: str = "head",
    tasks: Sequence[tuple[str, bool]] = (),
    *,
    eye: rrb.EyeControls3D | None = None,
    servo_range_s: tuple[float, float] | None = None,
    time_panel: rrb.TimePanel | None = None,
) -> rrb.Blueprint:
    """3D view of world and plan; camera image with tags; task errors; FSM and text logs.

    Args:
        camera: The camera whose image is shown.
        tasks: (task name, measured) of the controller's tasks known so far: one error plot
            each (one plot of every error while none is known).
        eye: Where the 3D view looks from (the viewer's choice if None).
        servo_range_s: Sim-time range (s) shown by the servoed tasks' plots (whole run if
            None), e.g. one approach.
        time_panel: Time panel settings, e.g. ``rrb.TimePanel(play_state="following")``.
    """
    scene = rrb.Spatial3DView(
        name="scene",
        origin="/",
        contents=["+ world/**", "+ plan/**", "- world/camera/**/image"],
        eye_controls=eye,
    )
    cam = rrb.Spatial2DView(name=f"camera {camera}", origin=f"world/camera/{camera}")
    errors = rrb.Horizontal(*_error_views(tasks, servo_range_s))
    side = rrb.Vertical(
        cam,
        _plot("vision error vs truth", "vision"),
        _plot("FSM part", "fsm"),
        rrb.TextLogView(name="events", contents=["+ log/**", "+ fsm/state"]),
        row_shares=[3, 1, 1, 2],
    )
    layout = rrb.Horizontal(
        rrb.Vertical(scene, errors, row_shares=[3, 2]), side, column_shares=[3, 2]
    )
    panels = (time_panel,) if time_panel is not None else ()
    return rrb.Blueprint(layout, *panels, collapse_panels=True)
