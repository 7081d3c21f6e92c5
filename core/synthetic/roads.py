"""Corridor layouts: a main road along x, with or without side roads, and its markings.

Every builder takes a layout.Draw and fills the layout's road geometry and markings. The demo's
four-way junction draws with the default style exactly what it always drew (the same random
draws in the same order); other styles change sizes, kinds and colours per core/standards.py.
"""
import math
from dataclasses import dataclass

import numpy as np
from shapely import affinity
from shapely.geometry import box
from shapely.ops import unary_union

from ..standards import CLASS_OF, COMMON
from . import shapes
from .style import MarkingStyle, Style

ARROWS = {
    "straight_arrow": shapes.straight_arrow,
    "straight_left_arrow": shapes.straight_left_arrow,
    "straight_right_arrow": shapes.straight_right_arrow,
    "left_right_arrow": shapes.left_right_arrow,
}
# drawn kinds beyond the four classes' own shapes: (class via CLASS_OF, shape)
TURNS = {
    "turn_left_arrow": lambda spec: shapes.turn_arrow(+1, spec),
    "turn_right_arrow": lambda spec: shapes.turn_arrow(-1, spec),
    "merge_arrow": lambda spec: shapes.merge_arrow(+1, spec),
}
# arrows per arm (inner lane, outer lane), varied between arms so every kind appears
_ARM_ARROWS = [("straight_left_arrow", "straight_right_arrow"),
               ("left_right_arrow", "straight_arrow"),
               ("straight_left_arrow", "straight_arrow"),
               ("straight_arrow", "straight_right_arrow")]
CROSSING_CLASS = "pedestrian_crossing"


def arrow_shape(kind, spec):
    """(class name, geometry along +x centred on the origin) of an arrow kind."""
    if kind in ARROWS:
        return kind, ARROWS[kind](spec=spec)
    return CLASS_OF[kind], TURNS[kind](spec)


@dataclass(frozen=True)
class ArmPlan:
    """Where things lie on an arm, as distances from the junction centre (arm frame x)."""
    crossing_x: float
    bike_x: float            # None: no bicycle crossing
    zone_x: float            # None: no waiting zone
    stop_x: float
    arrow_gap: float         # from the stop line to the arrows' tail (plus a draw of 0–2 m)
    edge_margin: float       # edge lines stop this far from the centre
    dash_margin: float
    text_x: float            # speed text centre


def arm_plan(lay, st):
    h = lay.half_road
    if st == MarkingStyle() and h == 7.0:
        # the demo's own numbers, written out so its scenes stay exactly as they were
        crossing = h + 1.0
        bike = crossing + 3.4
        zone = bike + 2.6
        return ArmPlan(crossing, bike, zone, zone + 3.4, 6.0, h + 7.4, h + 11.0, h + 26.0)
    x = h + 0.6
    crossing_x, x = x, x + st.crossing_len + 0.4
    bike_x = None
    if st.bike_crossing:
        bike_x, x = x, x + 1.2 + 4 * st.bike_square
    edge = x + 1.0 - 0.6
    zone_x = None
    if st.waiting_zone:
        zone_x, x = x, x + 3.4
    stop_x = x
    text_x = stop_x + 3.0 + st.arrow.length + 3.0 + st.text_h / 2
    return ArmPlan(crossing_x, bike_x, zone_x, stop_x, 1.5, edge, stop_x + st.stop_w + 0.2,
                   text_x)


def arm_transform(geom, cx, cy, angle):
    """Place a geometry drawn in an arm's frame (x outward from the centre) into the map."""
    return affinity.translate(affinity.rotate(geom, angle, origin=(0, 0), use_radians=True),
                              cx, cy)


def carriageway(lay):
    x0, y0, x1, y1 = lay.bounds
    h = lay.half_road
    parts = [box(x0, lay.road_y - h, x1, lay.road_y + h)]
    spans = lay.arm_spans or [(y0, y1)] * len(lay.intersections)
    parts += [box(cx - h, max(y0, lo), cx + h, min(y1, hi))
              for cx, (lo, hi) in zip(lay.intersections, spans)]
    return unary_union(parts)


def free_stretches(lay, margin, cuts=None):
    """x ranges of the main road away from intersections (or other `cuts`)."""
    x0, _, x1, _ = lay.bounds
    edges = [x0]
    for cx in (lay.intersections if cuts is None else cuts):
        edges += [cx - margin, cx + margin]
    edges.append(x1)
    return [(a, b) for a, b in zip(edges[::2], edges[1::2]) if b - a > 1.0]


def _lane_offsets(lay):
    """Offsets from the centre line of the lines between lanes of one direction."""
    return [k * lay.lane_w for k in range(1, lay.lanes)]


def road_lines(d, plan=None, cuts=None, closed_side=0):
    """Edge lines, centre line, kerb line and lane dashes along the main road.

    `closed_side` (+1 / −1): the side a T-junction leaves whole, whose edge line runs on.
    """
    lay, st, rng = d.lay, d.st, d.rng
    ry, h = lay.road_y, lay.half_road
    plan = plan or arm_plan(lay, st)
    edge_m, dash_m = plan.edge_margin, plan.dash_margin
    # edge and centre lines stop behind the crossings; dashes run up to the stop line
    for a, b in free_stretches(lay, edge_m, cuts):
        for side in (-1, 1):
            if side != closed_side:
                _edge(d, side, a, b)
        _centre(d, a, b)
    if closed_side:
        x0, _, x1, _ = lay.bounds
        _edge(d, closed_side, x0, x1)
    # kerb line on one side: no parking
    if st.kerb_line:
        for a, b in free_stretches(lay, h + 20.0, cuts):
            ky = ry - h + 0.08
            d.add("no_parking_line", box(a, ky - 0.06, b, ky + 0.06), st.kerb_line)
    for a, b in free_stretches(lay, dash_m, cuts):
        phase = rng.uniform(0, st.dash + st.gap)
        for side in (-1, 1):
            for off in _lane_offsets(lay):
                _dashes(d, ry + side * off, a + phase, b, st.line_w)


def _edge(d, side, a, b):
    edge_y = d.lay.road_y + side * (d.lay.half_road - 0.3)
    w = d.st.edge_w / 2
    d.add("edge_line", box(a, edge_y - w, b, edge_y + w))


def _centre(d, a, b):
    st, ry = d.st, d.lay.road_y
    w = st.centre_w / 2
    if st.centre == "dashed":
        _dashes(d, ry, a + float(d.extra.uniform(0, st.dash + st.gap)), b, st.centre_w,
                st.centre_colour, CLASS_OF["centre_dashed"])
        return
    # double line: no crossing, no U-turn
    offs = (-0.15, 0.15) if st == MarkingStyle() else (
        (0.0,) if st.centre == "single_solid" else (-(st.centre_gap + st.centre_w) / 2,
                                                    (st.centre_gap + st.centre_w) / 2))
    for off in offs:
        d.add("directional_restriction_line", box(a, ry + off - w, b, ry + off + w),
              st.centre_colour)


def _dashes(d, y, x, b, width, color="white", name="dashed_lane"):
    st = d.st
    while x + st.dash < b:
        d.add(name, box(x, y - width / 2, x + st.dash, y + width / 2), color)
        x += st.dash + st.gap


def _crossing(d, x0, place):
    """A pedestrian crossing of the style's kind, `x0` from the centre, across the arm."""
    st, h = d.st, d.lay.half_road
    if st.crossing == "ladder":
        g = shapes.ladder(x0, st.crossing_len, -h, h, st.stripe_w, st.stripe_gap)
    elif st.crossing == "dotted":
        g = shapes.dotted(x0, st.crossing_len, -h, h)
    else:
        g = shapes.stripes(x0, st.crossing_len, -h, h, st.stripe_w, st.stripe_gap)
    d.add(CROSSING_CLASS, place(g), kind=st.crossing)


def _lane_arrows(d, k):
    """Arrow kinds for the lanes of arm k, inner lane first."""
    n = d.lay.lanes
    if d.st == MarkingStyle() and n == 2:
        return _ARM_ARROWS[k]
    pick = lambda opts: opts[d.extra.integers(len(opts))]  # noqa: E731
    if n == 1:
        return (pick(("straight_arrow", "straight_left_arrow", "straight_right_arrow",
                      "left_right_arrow", "turn_left_arrow")),)
    inner = pick(("straight_left_arrow", "turn_left_arrow", "straight_arrow",
                  "left_right_arrow"))
    outer = pick(("straight_right_arrow", "turn_right_arrow", "straight_arrow"))
    return (inner,) + ("straight_arrow",) * (n - 2) + (outer,)


def intersection(d, cx, arms=(0, 1, 2, 3), give_way_arms=()):
    """Crossings, stop lines, waiting zones and arrows on the arms of one intersection."""
    lay, st, rng = d.lay, d.st, d.rng
    cy, h = lay.road_y, lay.half_road
    plan = arm_plan(lay, st)
    for k in arms:
        angle = k * math.pi / 2
        place = lambda g: arm_transform(g, cx, cy, angle)  # noqa: E731
        # Incoming traffic drives towards the centre (-x in the arm frame); its lanes lie at
        # +y (right-hand traffic seen from the driver).
        _crossing(d, plan.crossing_x, place)
        if plan.bike_x is not None:
            rows = (0.0, 1.6) if st == MarkingStyle() else (0.0, 0.8 + 2 * st.bike_square)
            d.add("bicycle_crossing", place(shapes.squares(plan.bike_x, -h, h, st.bike_square,
                                                           st.bike_square, rows)))
        if plan.zone_x is not None:
            zone = affinity.translate(shapes.outline_box(3.0, h - 0.5),
                                      plan.zone_x + 1.5, h / 2 + 0.1)
            d.add("motorcycle_waiting_zone", place(zone))
        stop_x = plan.stop_x
        if k in give_way_arms:
            _give_way(d, stop_x, place)
        else:
            d.add("stop_line", place(box(stop_x, 0.25, stop_x + st.stop_w, h - 0.3)))
        arrow_x = stop_x + plan.arrow_gap + rng.uniform(0, 2)
        for i, kind in enumerate(_lane_arrows(d, k)):
            lane_c = lay.lane_w * (i + 0.5)
            _arrow(d, kind, place, arrow_x + st.arrow.length / 2, lane_c)


def _arrow(d, kind, place, x, y, heading=math.pi):
    """An arrow centred at (x, y) of the frame `place` maps, pointing along `heading`."""
    name, shape = arrow_shape(kind, d.st.arrow)
    arrow = affinity.rotate(shape, heading, origin=(0, 0), use_radians=True)
    d.add(name, place(affinity.translate(arrow, x, y)), kind=kind)


def _give_way(d, x, place):
    """Give-way teeth or a broken give-way line across the incoming lanes (no class)."""
    h = d.lay.half_road
    if d.st.give_way == "teeth":
        g = shapes.shark_teeth(x, 0.25, h - 0.3, COMMON["give_way_tooth_base"].draw(d.extra),
                               COMMON["give_way_tooth_height"].draw(d.extra))
    else:
        g = shapes.broken_line(x, 0.25, h - 0.3, d.st.stop_w)
    d.other("give_way", place(g))


def speed_texts(d, at=None):
    """Speed-limit digits in the outer lane of each direction, `at` metres from each junction."""
    lay, st = d.lay, d.st
    plan = arm_plan(lay, st)
    for cx in (lay.intersections if at is None else at):
        for angle in (0.0, math.pi):
            text = affinity.rotate(_text(st), math.pi, origin=(0, 0), use_radians=True)
            g = arm_transform(affinity.translate(text, plan.text_x,
                                                 lay.lane_w * (lay.lanes - 0.5)),
                              cx, lay.road_y, angle)
            if lay.carriageway.contains(g):
                d.add("speed_limit_text", g)


def _text(st):
    if st == MarkingStyle():
        return shapes.speed_text("50")
    width = 0.32 * st.text_h
    return shapes.speed_text(st.speed, st.text_h, width, st.text_stroke)


# --- the layouts ------------------------------------------------------------------------------

def _junctions(d, every):
    """Side roads' x: evenly spaced (the demo); other styles move the junction off the scene's
    middle (and the main road off its axis), so some arms run long enough for their arrows."""
    lay = d.lay
    x0 = lay.origin[0]
    n_int = max(1, int(round(lay.width / every)))
    spacing = lay.width / n_int
    if d.style == Style():
        return [x0 + spacing * (i + 0.5) for i in range(n_int)]
    lay.road_y += lay.height * float(d.extra.uniform(-0.15, 0.15))
    return [x0 + spacing * (i + 0.5 + float(d.extra.uniform(-0.2, 0.2))) for i in range(n_int)]


def _setup(d, lanes=None, lane_w=None):
    lay, st = d.lay, d.st
    lay.lanes = st.lanes if lanes is None else lanes
    lay.lane_w = st.lane_w if lane_w is None else lane_w
    lay.half_road = lay.lanes * lay.lane_w


def four_way(d, every):
    lay = d.lay
    _setup(d)
    lay.intersections = _junctions(d, every)
    lay.carriageway = carriageway(lay)
    road_lines(d)
    for cx in lay.intersections:
        intersection(d, cx)
    speed_texts(d)


def t_junction(d, every):
    lay = d.lay
    _setup(d)
    lay.intersections = _junctions(d, every)
    side = 1 if d.extra.random() < 0.5 else -1
    _, y0, _, y1 = lay.bounds
    lay.arm_spans = [(lay.road_y, y1) if side > 0 else (y0, lay.road_y)] * len(lay.intersections)
    lay.carriageway = carriageway(lay)
    road_lines(d, closed_side=-side)
    # arms: 0 east, 1 north, 2 west, 3 south; the side road gives way to the main road
    arm = 1 if side > 0 else 3
    for cx in lay.intersections:
        intersection(d, cx, arms=(0, 2, arm), give_way_arms=(arm,))
    speed_texts(d)


def straight(d, every, highway=False):
    """A road with no junction: a mid-block crossing with stop lines (none on a highway)."""
    lay, st = d.lay, d.st
    _setup(d)
    lay.carriageway = carriageway(lay)
    xc = lay.origin[0] + lay.width * float(d.extra.uniform(0.35, 0.65))
    h = lay.half_road
    if highway:
        road_lines(d, cuts=[])
        _gore(d)
        for lane in range(lay.lanes):
            _arrow(d, "merge_arrow" if lane == 0 else "straight_arrow",
                   lambda g: g, xc + 8.0 * lane, lay.road_y - lay.lane_w * (lane + 0.5), 0.0)
        return
    plan = ArmPlan(0.0, None, None, st.crossing_len / 2 + 2.0, 3.0,
                   st.crossing_len / 2 + 1.0, st.crossing_len / 2 + 2.2 + st.stop_w, 0.0)
    road_lines(d, plan, cuts=[xc])
    for angle in (0.0, math.pi):
        place = lambda g, a=angle: arm_transform(g, xc, lay.road_y, a)  # noqa: E731
        if angle == 0.0:
            _crossing(d, -st.crossing_len / 2, place)
        d.add("stop_line", place(box(plan.stop_x, 0.25, plan.stop_x + st.stop_w, h - 0.3)))
        ax = plan.stop_x + 3.0 + float(d.extra.uniform(0, 2))
        for i, kind in enumerate(("straight_arrow",) * lay.lanes):
            _arrow(d, kind, place, ax + st.arrow.length / 2, lay.lane_w * (i + 0.5))
    _bike_lane(d)
    speed_texts(d, at=[xc])


def highway(d, every):
    straight(d, every, highway=True)


def _gore(d):
    """A hatched area where a lane leaves the highway (no class of its own)."""
    lay = d.lay
    x0, _, x1, _ = lay.bounds
    y = lay.road_y + lay.half_road - 0.3
    a = x0 + lay.width * float(d.extra.uniform(0.1, 0.4))
    length = float(d.extra.uniform(12.0, 25.0))
    wedge = box(a, y - 2.2, min(x1, a + length), y - 0.4)
    d.other("hatched_area", shapes.hatched(wedge, COMMON["hatch_width"].draw(d.extra),
                                           COMMON["hatch_gap"].draw(d.extra)))


def _bike_lane(d):
    """Half the time: a cycle lane along the right edge, with bicycle symbols (no class)."""
    lay, st = d.lay, d.st
    if d.extra.random() < 0.5:
        return
    y = lay.road_y - lay.half_road + 1.6
    x0, _, x1, _ = lay.bounds
    d.add(CLASS_OF["bicycle_lane_line"], box(x0, y - st.edge_w / 2, x1, y + st.edge_w / 2))
    for x in np.arange(x0 + 6.0, x1 - 3.0, float(d.extra.uniform(12.0, 25.0))):
        d.other("bicycle_symbol", affinity.translate(shapes.bicycle_symbol(), x, y - 0.8))


def narrow(d, every):
    """A narrow street, one lane each way, with few markings and cars parked along it."""
    lay, st = d.lay, d.st
    _setup(d, lanes=1)
    lay.carriageway = carriageway(lay)
    x0, _, x1, _ = lay.bounds
    if d.extra.random() < 0.6:
        _dashes(d, lay.road_y, x0 + float(d.extra.uniform(0, st.dash + st.gap)), x1,
                st.centre_w, st.centre_colour)
    xs = x0 + lay.width * float(d.extra.uniform(0.55, 0.8))
    d.add("stop_line", box(xs, lay.road_y - lay.half_road + 0.3, xs + st.stop_w,
                           lay.road_y - 0.2))
    if d.extra.random() < 0.7:
        text = affinity.translate(_text(st), xs - st.text_h / 2 - 4.0,
                                  lay.road_y - lay.lane_w / 2)
        if lay.carriageway.contains(text):
            d.add("speed_limit_text", text)


def parking_lot(d, every):
    """An aisle with stalls on both sides; small arrows on the aisle, a crossing over it."""
    lay, st = d.lay, d.st
    stall_w, stall_l = (COMMON[k].draw(d.extra) for k in ("stall_width", "stall_length"))
    aisle = float(d.extra.uniform(6.0, 7.5))
    lay.lanes, lay.lane_w = 1, aisle / 2
    lay.half_road = aisle / 2 + stall_l + 0.5
    lay.carriageway = carriageway(lay)
    x0, _, x1, _ = lay.bounds
    ry = lay.road_y
    lw = COMMON["stall_line_width"].draw(d.extra)
    lines = [box(x - lw / 2, ry + s * aisle / 2, x + lw / 2, ry + s * (aisle / 2 + stall_l))
             for s in (-1, 1) for x in np.arange(x0 + 1.0, x1, stall_w)]
    d.other("parking_stall", unary_union([g.envelope for g in lines]))
    lay.stalls = [(x + stall_w / 2, ry + s * (aisle / 2 + stall_l / 2))
                         for s in (-1, 1) for x in np.arange(x0 + 1.0, x1 - stall_w, stall_w)]
    for x in np.arange(x0 + 5.0, x1 - 5.0, float(d.extra.uniform(12.0, 20.0))):
        kind = ("straight_arrow", "turn_left_arrow", "turn_right_arrow")[d.extra.integers(3)]
        _arrow(d, kind, lambda g: g, x, ry - aisle / 4, 0.0)
        _arrow(d, "straight_arrow", lambda g: g, x + 3.0, ry + aisle / 4, math.pi)
    xc = x0 + lay.width * float(d.extra.uniform(0.3, 0.7))
    d.add(CROSSING_CLASS, arm_transform(shapes.stripes(0.0, 3.0, -aisle / 2, aisle / 2,
                                                        st.stripe_w, st.stripe_gap, 0.3),
                                         xc, ry, 0.0), kind="zebra")


BUILDERS = {"four_way": four_way, "t_junction": t_junction, "straight": straight,
            "highway": highway, "narrow": narrow, "parking_lot": parking_lot}
