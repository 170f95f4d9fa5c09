"""The viewer's default layout (a Rerun blueprint): the map and the camera in 3D beside the
input and rendered images, the plots below them; with semantics, a tab of the map coloured per
level and one of the semantic images. The user can rearrange it in the viewer."""
from __future__ import annotations

import rerun.blueprint as rrb

from . import entities as E


def default_blueprint(levels: int = 0) -> rrb.Blueprint:
    """The layout for a run whose tree has `levels` levels (0: no semantics)."""
    scene = [rrb.Spatial3DView(name="map and camera", origin="world",
                               contents=["+ world/**", "- " + E.MAP_LEVELS + "/**"])]
    if levels:
        scene.append(rrb.Spatial3DView(name="map per level", origin="world",
                                       contents=["+ " + E.CAMERA, "+ world/path/**", "+ " + E.MAP_LEVELS + "/**"]))
    images = [rrb.Grid(*[rrb.Spatial2DView(name=name, origin=origin) for name, origin in (
        ("input", E.INPUT_COLOR), ("render", E.RENDER_COLOR),
        ("input depth", E.INPUT_DEPTH), ("render depth", E.RENDER_DEPTH))], name="images")]
    if levels:
        semantic = [("labels", E.LABELS), ("prediction", E.PREDICTION)] + \
                   [(f"level {level}", E.LEVEL.format(level)) for level in range(levels)]
        images.append(rrb.Grid(*[rrb.Spatial2DView(name=name, origin=origin) for name, origin in semantic],
                               name="semantics"))
    plots = rrb.Tabs(
        rrb.TimeSeriesView(name="tracking loss", origin=E.TRACKING_LOSS),
        rrb.TimeSeriesView(name="tracking iterations", origin=E.TRACKING_ITERATIONS),
        rrb.TimeSeriesView(name="map", origin="stats/map"),
        rrb.TimeSeriesView(name="time", origin="stats/time"),
        rrb.TextLogView(name="events", origin=E.EVENTS),
        rrb.TextDocumentView(name="metrics", origin=E.METRICS))
    return rrb.Blueprint(
        rrb.Horizontal(rrb.Tabs(*scene), rrb.Vertical(rrb.Tabs(*images), plots, row_shares=[3, 2]),
                       column_shares=[3, 2]),
        collapse_panels=False)
