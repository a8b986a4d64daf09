"""The default layout: the 3D scene, the head camera, the task errors, the FSM and the logs."""

from __future__ import annotations

import rerun.blueprint as rrb


def default_blueprint(camera: str = "head") -> rrb.Blueprint:
    """3D view of world and plan; camera image with tags; error plots; FSM and text logs."""
    scene = rrb.Spatial3DView(
        name="scene", origin="/", contents=["+ world/**", "+ plan/**", "- world/camera/**/image"]
    )
    cam = rrb.Spatial2DView(name=f"camera {camera}", origin=f"world/camera/{camera}")
    errors = rrb.Vertical(
        rrb.TimeSeriesView(name="linear errors (m)", origin="errors",
                           contents=["+ errors/**/linear_m"]),
        rrb.TimeSeriesView(name="angular errors (rad)", origin="errors",
                           contents=["+ errors/**/angular_rad"]),
    )  # fmt: skip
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
