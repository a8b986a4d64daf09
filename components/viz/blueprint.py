"""The default layout: the 3D scene, the head camera, the task errors, the FSM and the logs."""

from __future__ import annotations

import rerun.blueprint as rrb


def default_blueprint(camera: str = "head") -> rrb.Blueprint:
    """3D view of world and plan; camera image with tags; task errors; FSM and text logs."""
    scene = rrb.Spatial3DView(
        name="scene", origin="/", contents=["+ world/**", "+ plan/**", "- world/camera/**/image"]
    )
    cam = rrb.Spatial2DView(name=f"camera {camera}", origin=f"world/camera/{camera}")
    # One plot for every task (entity filters only take ``**`` at the end, so linear and
    # angular norms of errors/<task>/level_<l>/ share it; both are of order 1e-2 here).
    errors = rrb.TimeSeriesView(name="task errors (m | rad)", origin="errors")
    side = rrb.Vertical(
        cam,
        rrb.TimeSeriesView(name="FSM part", origin="fsm"),
        rrb.TextLogView(name="events", contents=["+ log/**", "+ fsm/state"]),
        row_shares=[3, 1, 2],
    )
    return rrb.Blueprint(
        rrb.Horizontal(rrb.Vertical(scene, errors, row_shares=[3, 2]), side, column_shares=[3, 2]),
        collapse_panels=True,
    )
