"""The road's surface: repairs, cracks, manholes, wet patches, tar seams, concrete joints, and
paint that time has worn (missing pieces, ghosts of an old layout).

Surface items are (polygon, tone) patches: the ortho scales the asphalt's tone by 1 + 1.6·tone
and the LiDAR its reflectance by 1 + 2·tone, so both sensors see the same spots.
"""
import math

import numpy as np
from shapely import affinity
from shapely.geometry import LineString, Point, box
from shapely.ops import unary_union


def road_surface(d):
    """Asphalt repairs and cracks (texture in the ortho, slight reflectance change in LiDAR)."""
    lay, rng, sty = d.lay, d.rng, d.style.surface
    x0, y0, x1, y1 = lay.bounds
    area = lay.carriageway.area
    h = lay.half_road
    for _ in range(int(area / sty.m2_per_patch)):
        px, py = rng.uniform(x0, x1), lay.road_y + rng.uniform(-h, h)
        w, hh = rng.uniform(0.8, 4.0), rng.uniform(0.6, 2.5)
        patch = affinity.rotate(box(px, py, px + w, py + hh), rng.uniform(-10, 10))
        lay.patches.append((patch.intersection(lay.carriageway), float(rng.uniform(-0.12, 0.1))))
    for _ in range(int(area / sty.m2_per_crack)):
        p = np.array([rng.uniform(x0, x1), lay.road_y + rng.uniform(-h, h)])
        pts = [p.copy()]
        heading = rng.uniform(0, 2 * math.pi)
        for _ in range(rng.integers(4, 12)):
            heading += rng.normal(0, 0.5)
            p = p + 0.35 * np.array([math.cos(heading), math.sin(heading)])
            pts.append(p.copy())
        lay.cracks.append(LineString(pts))


def polygonal(geom):
    """The polygon parts of a geometry (an intersection may add lines and points)."""
    if geom.geom_type in ("Polygon", "MultiPolygon"):
        return geom
    parts = [g for g in getattr(geom, "geoms", [geom]) if g.geom_type in ("Polygon",
                                                                        "MultiPolygon")]
    return unary_union(parts) if parts else None


def _patch(lay, geom, tone):
    geom = polygonal(geom.intersection(lay.carriageway))
    if geom is not None and not geom.is_empty:
        lay.patches.append((geom, float(tone)))


def extras(d):
    """What a non-default style adds: manholes, wet patches, tar seams, concrete joints, ghost
    markings. All from the style's own random stream."""
    lay, rng, sty = d.lay, d.extra, d.style.surface
    road = lay.carriageway

    def spot():
        minx, miny, maxx, maxy = road.bounds
        for _ in range(50):
            p = Point(rng.uniform(minx, maxx), rng.uniform(miny, maxy))
            if road.contains(p):
                return p
        return road.representative_point()

    for _ in range(sty.manholes):
        lid = spot().buffer(float(rng.uniform(0.3, 0.45)), 32)
        _patch(lay, lid, rng.uniform(-0.25, 0.25))
    for _ in range(sty.wet):
        c = spot()
        blob = unary_union([Point(c.x + rng.normal(0, 1.0), c.y + rng.normal(0, 0.6))
                            .buffer(float(rng.uniform(0.5, 1.6)), 24) for _ in range(4)])
        _patch(lay, blob, rng.uniform(-0.35, -0.2))
    for _ in range(sty.tar_seams):
        a, b = spot(), spot()
        seam = LineString([(a.x, a.y), (b.x, a.y + 0.1 * (b.y - a.y))]).buffer(
            float(rng.uniform(0.015, 0.04)))
        _patch(lay, seam, -0.3)
    if sty.material == "concrete":
        _slab_joints(lay, rng)
    _ghosts(d)


def _slab_joints(lay, rng):
    """Concrete slabs: transverse joints every 4.5–6 m and longitudinal ones between lanes."""
    x0, y0, x1, y1 = lay.bounds
    step = float(rng.uniform(4.5, 6.0))
    joints = [box(x, y0, x + 0.012, y1) for x in np.arange(x0 + rng.uniform(0, step), x1, step)]
    joints += [box(x0, y, x1, y + 0.012) for y in
               lay.road_y + lay.lane_w * np.arange(-lay.lanes, lay.lanes + 1)]
    _patch(lay, unary_union(joints), -0.25)


def _ghosts(d):
    """Old markings of an earlier layout, nearly worn away, next to where paint is now."""
    lay, rng = d.lay, d.extra
    shapes_now = [m for m in lay.markings if m.geometry.area < 20.0]
    for _ in range(d.st.ghosts if shapes_now else 0):
        m = shapes_now[rng.integers(len(shapes_now))]
        moved = affinity.translate(m.geometry, float(rng.uniform(-2.0, 2.0)),
                                   float(rng.uniform(-1.2, 1.2)))
        moved = polygonal(moved.intersection(lay.carriageway))
        if moved is None:
            continue
        d.other("ghost", moved, m.color,
                wear=float(rng.uniform(0.75, 0.95)))


def missing_piece(geom, rng):
    """A band across a marking where the paint has gone, so the marking shows in two pieces."""
    rect = geom.minimum_rotated_rectangle
    ring = np.asarray(rect.exterior.coords)[:4]
    sides = [ring[1] - ring[0], ring[2] - ring[1]]
    long_side = max(sides, key=lambda v: float(np.hypot(*v)))
    length = float(np.hypot(*long_side))
    if length < 0.5:
        return None
    u = long_side / length
    centre = np.asarray(rect.centroid.coords[0]) + u * length * float(rng.uniform(-0.3, 0.3))
    width = float(rng.uniform(0.1, min(0.6, 0.3 * length)))
    band = box(-width / 2, -length, width / 2, length)
    band = affinity.rotate(band, math.degrees(math.atan2(u[1], u[0])), origin=(0, 0))
    return affinity.translate(band, *centre)
