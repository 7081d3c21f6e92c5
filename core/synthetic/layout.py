"""Road scene as vector truth: make_layout draws one from a seed and a Style.

The layout is pure geometry in map coordinates (core/synthetic/model.py); `ortho.py` paints it
as a UAV image and `lidar.py` scans it as an MLS drive, so both sensors see the same world.
Everything is drawn from seeded generators, so a seed (and a style) gives the same scene every
time. The default style is the demo's: a main road along the scene's x axis, four lanes (two
each way, right-hand traffic), crossed by side roads at intersections; lanes 3.5 m, kerbs
0.15 m high, sidewalks 3 m, then building façades. Other layouts (style.LAYOUTS) come from
roads.py (corridors: junctions, straight roads, highways, narrow streets, parking lots) and
places.py (curves and roundabouts).
"""
import numpy as np
from shapely.geometry import LineString, box
from shapely.ops import unary_union

from ..classes import class_id
from . import occluders, places, roads, surface
from .model import (DASH_L, GAP_L, HALF_ROAD, KERB_H, LANE_W, LINE_W, SIDEWALK_W,  # noqa: F401
                    Box, Marking, Pole, SceneLayout, Tree)
from .style import Style, check_layout

DEPTH = 64.0    # metres across the main road: room for the side roads' arms, arrows included


class Draw:
    """What the drawing functions share: the layout, the style, and two random streams.

    `rng` is the layout's own stream, drawn in the order the demo layout always drew it;
    `extra` feeds everything a non-default style adds, so those additions never shift the
    demo's draws.
    """

    def __init__(self, lay, rng, extra, style):
        self.lay, self.rng, self.extra, self.style = lay, rng, extra, style
        self.st = style.markings
        self.scene = box(*lay.bounds)

    def _clip(self, geom):
        if geom.is_empty or not geom.intersects(self.scene):
            return None
        geom = surface.polygonal(geom.intersection(self.scene))  # arms may run past the edge
        return geom if geom is not None and geom.area >= 0.02 else None

    def add(self, name, geom, color="white", kind=""):
        """A marking of class `name`: clipped to the scene, its wear drawn."""
        geom = self._clip(geom)
        if geom is None:
            return
        wear = float(self.rng.uniform(0.0, self.st.wear_max))
        contrast, missing = self._decay(geom)
        self.lay.markings.append(Marking(class_id(name), geom, wear, color, contrast, missing,
                                         kind or name))

    def other(self, kind, geom, color="white", wear=None):
        """Paint of no class (give-way teeth, stall lines, ghosts …): in both sensors, not in the
        truth classes."""
        geom = self._clip(geom)
        if geom is None:
            return
        wear = float(self.extra.uniform(0.0, self.st.wear_max)) if wear is None else wear
        contrast, missing = self._decay(geom)
        self.lay.other_paint.append(Marking(0, geom, wear, color, contrast, missing, kind))

    def _decay(self, geom):
        """Contrast left and a missing piece, for styles that wear paint beyond the demo's."""
        contrast, missing = 1.0, None
        if self.st.contrast_min < 1.0:
            contrast = float(self.extra.uniform(self.st.contrast_min, 1.0))
        if self.st.missing > 0 and self.extra.random() < self.st.missing:
            missing = surface.missing_piece(geom, self.extra)
            if missing is not None and missing.intersection(geom).area < 0.005:
                missing = None   # the band fell between a crossing's bars
        return contrast, missing


def make_layout(seed=0, length=80.0, origin=(250000.0, 2650000.0), intersection_every=150.0,
                style=None, depth=DEPTH):
    """Build a scene `length` × `depth` metres: the style's layout (default: the demo's main
    road with an intersection every `intersection_every` metres, at least one, and markings of
    every class), cars, trees, poles."""
    style = style or Style()
    check_layout(style.layout)
    rng = np.random.default_rng(seed)
    extra = np.random.default_rng([seed, 1314])
    x0, y0 = origin
    lay = SceneLayout(origin=origin, width=float(length), height=float(depth),
                      road_y=y0 + depth / 2, style=style)
    d = Draw(lay, rng, extra, style)
    if style.layout in places.BUILDERS:
        places.BUILDERS[style.layout](d, intersection_every)
    else:
        roads.BUILDERS[style.layout](d, intersection_every)
        surface.road_surface(d)
        occluders.furniture(d)
        lay.trajectory = LineString([(x0 - 5.0, lay.road_y - lay.lane_w / 2 - 0.2),
                                     (x0 + length + 5.0, lay.road_y - lay.lane_w / 2 + 0.2)])
        if style.lidar.passes > 1:   # and back along the other side
            lay.passes = [LineString([(x0 + length + 5.0, lay.road_y + lay.lane_w / 2 + 0.2),
                                      (x0 - 5.0, lay.road_y + lay.lane_w / 2 - 0.2)])]
    surface.extras(d)
    occluders.extras(d)
    return lay


def markings_union(lay):
    """All paint as one geometry (for masks and tests)."""
    return unary_union([m.geometry for m in lay.markings])
