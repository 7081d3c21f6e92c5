"""Free layouts, whose road is no corridor along x: a curve and a roundabout.

Their paved area is a polygon (SceneLayout.free_road) on flat ground; markings follow the road's
centre line (curve) or its rings and arms (roundabout). The random draws all come from the
style's own stream, as these layouts are new.
"""
import math
from dataclasses import replace

import numpy as np
from shapely import affinity
from shapely.geometry import LineString, Point, box
from shapely.ops import substring, unary_union

from .model import SIDEWALK_W, Box, Pole, Tree
from .occluders import _car, _overlaps
from .roads import _arrow, _crossing, _give_way, _lane_arrows, _text, arm_transform
from .surface import road_surface


def _band(line, width):
    return line.buffer(width / 2, cap_style="flat")


def _in_scene(lay, road):
    """The paved polygon within reach of the scene (the drive starts 5 m outside it); rasters
    burn a geometry over its whole bounding box, so arms must not run on far."""
    return road.intersection(box(*lay.bounds).buffer(6.0, join_style="mitre"))


def _along(line, offset):
    """A line parallel to `line`, `offset` metres to its left (negative: right)."""
    return line if offset == 0 else line.offset_curve(offset)


def _dashed(d, line, width, color="white", name="dashed_lane"):
    st = d.st
    s = float(d.extra.uniform(0, st.dash + st.gap))
    while s + st.dash < line.length:
        d.add(name, _band(substring(line, s, s + st.dash), width), color)
        s += st.dash + st.gap


def _pose(line, s):
    """(x, y, heading) at distance s along a line."""
    p, q = line.interpolate(s), line.interpolate(min(line.length, s + 0.5))
    return p.x, p.y, math.atan2(q.y - p.y, q.x - p.x)


def _placed(x, y, heading):
    return lambda g: arm_transform(g, x, y, heading)


def _lines_along(d, centre):
    """Edge lines, centre line and lane dashes along a centre line (traffic right-handed)."""
    lay, st = d.lay, d.st
    h = lay.half_road
    for side in (-1, 1):
        d.add("edge_line", _band(_along(centre, side * (h - 0.3)), st.edge_w))
        for k in range(1, lay.lanes):
            _dashed(d, _along(centre, side * k * lay.lane_w), st.line_w)
    if st.centre == "dashed":
        _dashed(d, centre, st.centre_w, st.centre_colour)
    else:
        offs = (0.0,) if st.centre == "single_solid" else (-(st.centre_gap + st.centre_w) / 2,
                                                           (st.centre_gap + st.centre_w) / 2)
        for off in offs:
            d.add("directional_restriction_line", _band(_along(centre, off), st.centre_w),
                  st.centre_colour)


def _cars_along(d, lanes, survey):
    """Moving cars on lane centre lines (heading with the line), different in each epoch."""
    lay, rng = d.lay, d.extra
    total = sum(line.length for line, _ in lanes)
    n = max(2, int(total / d.style.occluders.car_every / 2))
    for target in (lay.ortho_cars, lay.lidar_cars):
        for _ in range(n):
            line, forward = lanes[rng.integers(len(lanes))]
            x, y, heading = _pose(line, float(rng.uniform(0, line.length)))
            if target is lay.lidar_cars and survey.distance(Point(x, y)) < 1.5:
                continue  # the survey vehicle drives there
            car = _car(rng, x, y, heading if forward else heading + math.pi)
            if not _overlaps(car, target):
                target.append(car)


def _trees_along(d, line, side_offset, poles=True):
    lay, rng, oc = d.lay, d.extra, d.style.occluders
    edge = _along(line, side_offset)
    s = float(rng.uniform(2, 6))
    while s < edge.length:
        p = edge.interpolate(s)
        if not lay.carriageway.buffer(1.0).contains(p):
            lay.trees.append(Tree(p.x, p.y, 0.15, float(rng.uniform(*oc.crown_r)),
                                  float(rng.uniform(4.5, 6.0))))
        s += float(rng.uniform(*oc.tree_gap))
    if poles:
        inner = _along(line, side_offset - math.copysign(0.7, side_offset))
        for s in np.arange(float(rng.uniform(10, 20)), inner.length, 25.0):
            p = inner.interpolate(s)
            if all(math.hypot(p.x - t.x, p.y - t.y) > 1.5 for t in lay.trees):
                lay.poles.append(Pole(p.x, p.y, 0.12, 8.0))


def _walls(d):
    """Buildings along the top and bottom of the scene, where the road leaves room."""
    lay, rng = d.lay, d.extra
    x0, y0, x1, y1 = lay.bounds
    reach = lay.carriageway.buffer(SIDEWALK_W + 0.6)
    for side, edge in ((1, y1), (-1, y0)):
        foot = edge - side * 3.0
        strip = box(x0, min(foot, edge + side * 4.0), x1, max(foot, edge + side * 4.0))
        if not strip.intersects(reach):
            lay.walls.append(Box((x0 + x1) / 2, foot + side * 2.0, x1 - x0, 4.0,
                                 float(rng.uniform(*d.style.occluders.building_h)), 0.0, "wall",
                                 (160, 150, 140)))


def curve(d, every):
    """A road bending through the scene on one circular arc."""
    lay, st, rng = d.lay, d.st, d.extra
    x0, y0, x1, y1 = lay.bounds
    lay.lanes, lay.lane_w = max(2, st.lanes), st.lane_w
    h = lay.half_road = lay.lanes * lay.lane_w
    chord = lay.width + 10.0
    room = max(2.0, 0.45 * lay.height - h)
    radius = max(chord / 2 + 1.0, float(rng.uniform(0.55, 1.5)) * chord)
    sag = min(room, radius - math.sqrt(radius ** 2 - (chord / 2) ** 2))
    bend = 1 if rng.random() < 0.5 else -1
    xs = np.linspace(x0 - 5.0, x1 + 5.0, 121)
    t = (xs - (x0 + x1) / 2) / (chord / 2)
    ys = lay.road_y + bend * sag * (0.5 - t * t)
    centre = LineString(np.column_stack([xs, ys]))
    lay.free_road = _in_scene(lay, _band(centre, 2 * h))
    lay.carriageway = lay.free_road
    _lines_along(d, centre)
    for k in range(lay.lanes):
        lane = _along(centre, -(k + 0.5) * lay.lane_w)
        x, y, heading = _pose(lane, lane.length * float(rng.uniform(0.3, 0.6)))
        _arrow(d, "straight_arrow", _placed(x, y, heading), 0.0, 0.0, 0.0)
    text_lane = _along(centre, (lay.lanes - 0.5) * lay.lane_w)
    x, y, heading = _pose(text_lane, text_lane.length * 0.4)
    text = arm_transform(_text(st), x, y, heading + math.pi)
    if lay.carriageway.contains(text):
        d.add("speed_limit_text", text)
    lay.trajectory = _along(centre, -lay.lane_w / 2 - 0.2)
    if d.style.lidar.passes > 1:
        lay.passes = [LineString(list(_along(centre, lay.lane_w / 2 + 0.2).coords)[::-1])]
    road_surface(d)
    lanes = [(_along(centre, s * (k + 0.5) * lay.lane_w), s < 0)
             for s in (-1, 1) for k in range(lay.lanes)]
    _cars_along(d, lanes, lay.trajectory)
    for side in (-1, 1):
        _trees_along(d, centre, side * (h + 1.2))
    _walls(d)


def roundabout(d, every):
    """A roundabout in the scene's middle: a ring round a raised island, with four arms."""
    lay, st, rng = d.lay, d.st, d.extra
    x0, y0, x1, y1 = lay.bounds
    xc, yc = (x0 + x1) / 2, lay.road_y
    lay.lanes, lay.lane_w = 1, st.lane_w
    h = lay.half_road = lay.lane_w
    ring_lanes = 1 + int(rng.random() < 0.5)
    ring_w = ring_lanes * float(rng.uniform(4.5, 5.5))
    # the island shrinks in small scenes, so the approaches (crossing, arrows) stay in them
    room = 0.5 * min(lay.width, lay.height) - 10.0 - ring_w
    island = max(2.5, min(float(rng.uniform(4.0, 9.0)), room))
    outer = island + ring_w
    arms = [arm_transform(box(0.0, -h, 2 * max(lay.width, lay.height), h), xc, yc,
                          k * math.pi / 2) for k in range(4)]
    disc = Point(xc, yc).buffer(outer, 128)
    hole = Point(xc, yc).buffer(island, 128)
    lay.free_road = _in_scene(lay, unary_union([disc] + arms).difference(hole))
    lay.carriageway = lay.free_road
    ring = lambda r: Point(xc, yc).buffer(r, 128).exterior  # noqa: E731
    d.add("edge_line", _band(ring(island + 0.3), st.edge_w))
    outer_edge = _band(ring(outer - 0.3), st.edge_w)
    arm_mouths = unary_union([a.buffer(0.5) for a in arms])
    d.add("edge_line", outer_edge.difference(arm_mouths))
    if ring_lanes > 1:
        _dashed(d, ring((island + outer) / 2), st.line_w)
    for k in range(4):
        angle = k * math.pi / 2
        place = lambda g, a=angle: arm_transform(g, xc, yc, a)  # noqa: E731
        entry = outer + 0.3
        _give_way(d, entry, place)
        d.add("directional_restriction_line" if st.centre != "dashed" else "dashed_lane",
              place(box(outer + 0.5, -st.centre_w / 2, outer + 40.0, st.centre_w / 2)),
              st.centre_colour)
        for side in (-1, 1):
            d.add("edge_line", place(box(outer + 0.5, side * (h - 0.3) - st.edge_w / 2,
                                         outer + 40.0, side * (h - 0.3) + st.edge_w / 2)))
        shifted = replace(st, crossing_len=min(st.crossing_len, 3.0))
        d.st = shifted     # crossings near a ring are short
        _crossing(d, outer + 2.0, place)
        d.st = st
        kind = _lane_arrows(d, k)[0]
        _arrow(d, kind, place, outer + 2.0 + shifted.crossing_len + 2.0 + st.arrow.length / 2,
               lay.lane_w / 2)
    rm = (island + outer) / 2
    lay.trajectory = _through(xc, yc, rm, -lay.lane_w / 2, x0 - 5.0, x1 + 5.0)
    if d.style.lidar.passes > 1:   # back from the east, round the north half
        lay.passes = [_through(xc, yc, rm, lay.lane_w / 2, x1 + 5.0, x0 - 5.0)]
    road_surface(d)
    lanes = [(LineString([(xc + outer + 1, yc - lay.lane_w / 2), (x1, yc - lay.lane_w / 2)]),
              True), (ring(rm), True)]
    _cars_along(d, lanes, lay.trajectory)
    for _ in range(int(rng.integers(1, 3))):
        a, r = float(rng.uniform(0, 2 * math.pi)), float(rng.uniform(0, 0.5 * island))
        lay.trees.append(Tree(xc + r * math.cos(a), yc + r * math.sin(a), 0.2,
                              float(rng.uniform(2.0, min(4.0, island))), 5.0))
    _walls(d)


def _through(xc, yc, rm, lane_off, x_from, x_to):
    """A drive along y = yc + lane_off into the ring, counter-clockwise round half of it (the
    half on the lane's side), and out the far arm."""
    dx = math.sqrt(max(rm ** 2 - lane_off ** 2, 1.0))
    west, east = math.atan2(lane_off, -dx) % (2 * math.pi), math.atan2(lane_off, dx) % (2 * math.pi)
    a0, a1 = (west, east) if x_from < x_to else (east, west)
    arc = [(xc + rm * math.cos(a), yc + rm * math.sin(a)) for a in np.linspace(a0, a1, 48)]
    return LineString([(x_from, yc + lane_off)] + arc + [(x_to, yc + lane_off)])


BUILDERS = {"curve": curve, "roundabout": roundabout}
