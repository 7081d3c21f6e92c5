"""Road scene as vector truth: roads, markings with their class, and the objects around them.

The layout is pure geometry in map coordinates; `ortho.py` paints it as a UAV image and
`lidar.py` scans it as an MLS drive, so both sensors see the same world. Everything is drawn
from one seeded generator, so a seed gives the same scene every time.

Road model: a main road along the scene's x axis, four lanes (two each way, right-hand
traffic), crossed by side roads at intersections. Lanes are 3.5 m, kerbs 0.15 m high,
sidewalks 3 m, then building façades.
"""
import math
from dataclasses import dataclass, field

import numpy as np
from shapely import affinity
from shapely.geometry import LineString, box
from shapely.ops import unary_union

from ..classes import class_id
from . import shapes

LANE_W = 3.5
HALF_ROAD = 2 * LANE_W          # carriageway half width
SIDEWALK_W = 3.0
KERB_H = 0.15
LINE_W = 0.15
DASH_L, GAP_L = 4.0, 6.0


@dataclass
class Marking:
    class_id: int
    geometry: object             # shapely Polygon/MultiPolygon, map coordinates
    wear: float                  # 0 = fresh paint, 1 = worn away
    color: str = "white"         # white, yellow or red paint


@dataclass
class Box:
    """An oriented box standing on the ground: cars, walls."""
    cx: float
    cy: float
    length: float
    width: float
    height: float
    heading: float               # radians, of the length axis
    kind: str                    # "car", "wall"
    color: tuple = (120, 120, 120)
    z0: float = 0.0

    def footprint(self):
        rect = box(-self.length / 2, -self.width / 2, self.length / 2, self.width / 2)
        rect = affinity.rotate(rect, self.heading, origin=(0, 0), use_radians=True)
        return affinity.translate(rect, self.cx, self.cy)


@dataclass
class Tree:
    x: float
    y: float
    trunk_r: float
    crown_r: float
    crown_z: float               # height of the crown centre above ground


@dataclass
class Pole:
    x: float
    y: float
    radius: float
    height: float


@dataclass
class SceneLayout:
    origin: tuple                # map coordinates of the scene's lower-left corner
    width: float                 # metres along x
    height: float                # metres along y
    road_y: float                # map y of the main road's centre line
    markings: list = field(default_factory=list)
    carriageway: object = None   # shapely geometry of the paved road
    patches: list = field(default_factory=list)   # (polygon, tone) asphalt repairs
    cracks: list = field(default_factory=list)    # LineStrings
    ortho_cars: list = field(default_factory=list)  # cars at flight time
    lidar_cars: list = field(default_factory=list)  # cars at drive time
    walls: list = field(default_factory=list)
    trees: list = field(default_factory=list)
    poles: list = field(default_factory=list)
    trajectory: object = None    # LineString driven by the MLS vehicle
    intersections: list = field(default_factory=list)  # map x of side-road centre lines

    @property
    def bounds(self):
        x0, y0 = self.origin
        return (x0, y0, x0 + self.width, y0 + self.height)

    def ground_height(self, x, y):
        """Ground z at map x, y: road surface with camber, sidewalks a kerb higher."""
        v = np.abs(np.asarray(y, dtype=float) - self.road_y)
        z = 20.0 - 0.02 * v                          # 2 % camber off the crown
        on_road = self.on_carriageway(x, y)
        return np.where(on_road, z, z + KERB_H)

    def on_carriageway(self, x, y):
        """True where (x, y) is on the paved road (main road or a side road)."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        inside = np.abs(y - self.road_y) <= HALF_ROAD
        for cx in self.intersections:
            inside |= np.abs(x - cx) <= HALF_ROAD
        return inside


def make_layout(seed=0, length=80.0, origin=(250000.0, 2650000.0), intersection_every=150.0):
    """Build a scene: a main road of `length` metres with an intersection every
    `intersection_every` metres (at least one), markings of every class, cars, trees, poles."""
    rng = np.random.default_rng(seed)
    depth = 64.0  # room for the side roads' arms, arrows included
    x0, y0 = origin
    lay = SceneLayout(origin=origin, width=float(length), height=float(depth),
                      road_y=y0 + depth / 2)
    n_int = max(1, int(round(length / intersection_every)))
    spacing = length / n_int
    lay.intersections = [x0 + spacing * (i + 0.5) for i in range(n_int)]
    lay.carriageway = _carriageway(lay)
    _road_lines(lay, rng)
    for cx in lay.intersections:
        _intersection(lay, cx, rng)
    _speed_texts(lay, rng)
    _surface(lay, rng)
    _furniture(lay, rng)
    lay.trajectory = LineString([(x0 - 5.0, lay.road_y - LANE_W / 2 - 0.2),
                                 (x0 + length + 5.0, lay.road_y - LANE_W / 2 + 0.2)])
    return lay


def _carriageway(lay):
    x0, y0, x1, y1 = lay.bounds
    parts = [box(x0, lay.road_y - HALF_ROAD, x1, lay.road_y + HALF_ROAD)]
    parts += [box(cx - HALF_ROAD, y0, cx + HALF_ROAD, y1) for cx in lay.intersections]
    return unary_union(parts)


def _free_stretches(lay, margin):
    """x ranges of the main road away from intersections (where lane lines run)."""
    x0, _, x1, _ = lay.bounds
    cuts = [x0]
    for cx in lay.intersections:
        cuts += [cx - margin, cx + margin]
    cuts.append(x1)
    return [(a, b) for a, b in zip(cuts[::2], cuts[1::2]) if b - a > 1.0]


def _add(lay, name, geom, rng, color="white"):
    scene = box(*lay.bounds)
    if not geom.intersects(scene):
        return
    geom = geom.intersection(scene)  # arms may run past the scene's edge
    if geom.area < 0.02:
        return
    lay.markings.append(Marking(class_id(name), geom, float(rng.uniform(0.0, 0.45)), color))


def _road_lines(lay, rng):
    ry = lay.road_y
    # edge and centre lines stop behind the crossings; dashes run up to the stop line
    for a, b in _free_stretches(lay, HALF_ROAD + 7.4):
        for side in (-1, 1):
            edge_y = ry + side * (HALF_ROAD - 0.3)
            _add(lay, "edge_line", box(a, edge_y - LINE_W / 2, b, edge_y + LINE_W / 2), rng)
        # double yellow centre line: no crossing, no U-turn
        for off in (-0.15, 0.15):
            _add(lay, "directional_restriction_line",
                 box(a, ry + off - 0.06, b, ry + off + 0.06), rng, "yellow")
    # red kerb line on one side: no parking
    for a, b in _free_stretches(lay, HALF_ROAD + 20.0):
        ky = ry - HALF_ROAD + 0.08
        _add(lay, "no_parking_line", box(a, ky - 0.06, b, ky + 0.06), rng, "red")
    for a, b in _free_stretches(lay, HALF_ROAD + 11.0):
        phase = rng.uniform(0, DASH_L + GAP_L)
        for side in (-1, 1):
            ly = ry + side * LANE_W
            x = a + phase
            while x + DASH_L < b:
                _add(lay, "dashed_lane", box(x, ly - 0.06, x + DASH_L, ly + 0.06), rng)
                x += DASH_L + GAP_L


def _arm_transform(geom, cx, cy, angle):
    """Place a geometry drawn in an arm's frame (x outward from the centre) into the map."""
    return affinity.translate(affinity.rotate(geom, angle, origin=(0, 0), use_radians=True),
                              cx, cy)


ARROWS = {
    "straight_arrow": shapes.straight_arrow,
    "straight_left_arrow": shapes.straight_left_arrow,
    "straight_right_arrow": shapes.straight_right_arrow,
    "left_right_arrow": shapes.left_right_arrow,
}
# arrows per arm (inner lane, outer lane), varied between arms so every kind appears
_ARM_ARROWS = [("straight_left_arrow", "straight_right_arrow"),
               ("left_right_arrow", "straight_arrow"),
               ("straight_left_arrow", "straight_arrow"),
               ("straight_arrow", "straight_right_arrow")]


def _intersection(lay, cx, rng):
    """Crossings, stop lines, waiting zones and arrows on the four arms of one intersection."""
    cy = lay.road_y
    for k in range(4):
        angle = k * math.pi / 2
        place = lambda g: _arm_transform(g, cx, cy, angle)  # noqa: E731
        # Incoming traffic drives towards the centre (-x in the arm frame); its lanes lie at
        # +y (right-hand traffic seen from the driver).
        zebra_x0 = HALF_ROAD + 1.0
        stripes = [box(zebra_x0, y, zebra_x0 + 3.0, y + 0.4)
                   for y in np.arange(-HALF_ROAD + 0.5, HALF_ROAD - 0.4, 0.8)]
        _add(lay, "pedestrian_crossing", place(unary_union(stripes)), rng)
        bike_x0 = zebra_x0 + 3.4
        squares = [box(bike_x0 + dx, y, bike_x0 + dx + 0.4, y + 0.4)
                   for dx in (0.0, 1.6) for y in np.arange(-HALF_ROAD + 0.5, HALF_ROAD - 0.4, 0.8)]
        _add(lay, "bicycle_crossing", place(unary_union(squares)), rng)
        zone_x0 = bike_x0 + 2.6
        zone = affinity.translate(shapes.outline_box(3.0, HALF_ROAD - 0.5),
                                  zone_x0 + 1.5, HALF_ROAD / 2 + 0.1)
        _add(lay, "motorcycle_waiting_zone", place(zone), rng)
        stop_x = zone_x0 + 3.4
        _add(lay, "stop_line", place(box(stop_x, 0.25, stop_x + 0.4, HALF_ROAD - 0.3)), rng)
        inner, outer = _ARM_ARROWS[k]
        arrow_x = stop_x + 6.0 + rng.uniform(0, 2)
        for name, lane_c in ((inner, LANE_W / 2), (outer, LANE_W * 1.5)):
            # drawn along +x, rotated to point at the centre (-x)
            arrow = affinity.rotate(ARROWS[name](), math.pi, origin=(0, 0), use_radians=True)
            _add(lay, name, place(affinity.translate(arrow, arrow_x + 2.5, lane_c)), rng)


def _speed_texts(lay, rng):
    """A '50' in the outer lane of each direction, before the first intersection."""
    for cx in lay.intersections:
        for angle in (0.0, math.pi):
            text = affinity.rotate(shapes.speed_text("50"), math.pi, origin=(0, 0),
                                   use_radians=True)
            g = _arm_transform(affinity.translate(text, HALF_ROAD + 26.0, LANE_W * 1.5),
                               cx, lay.road_y, angle)
            if lay.carriageway.contains(g):
                _add(lay, "speed_limit_text", g, rng)


def _surface(lay, rng):
    """Asphalt repairs and cracks (texture in the ortho, slight reflectance change in LiDAR)."""
    x0, y0, x1, y1 = lay.bounds
    area = lay.carriageway.area
    for _ in range(int(area / 120)):
        px, py = rng.uniform(x0, x1), lay.road_y + rng.uniform(-HALF_ROAD, HALF_ROAD)
        w, h = rng.uniform(0.8, 4.0), rng.uniform(0.6, 2.5)
        patch = affinity.rotate(box(px, py, px + w, py + h), rng.uniform(-10, 10))
        lay.patches.append((patch.intersection(lay.carriageway), float(rng.uniform(-0.12, 0.1))))
    for _ in range(int(area / 60)):
        p = np.array([rng.uniform(x0, x1), lay.road_y + rng.uniform(-HALF_ROAD, HALF_ROAD)])
        pts = [p.copy()]
        heading = rng.uniform(0, 2 * math.pi)
        for _ in range(rng.integers(4, 12)):
            heading += rng.normal(0, 0.5)
            p = p + 0.35 * np.array([math.cos(heading), math.sin(heading)])
            pts.append(p.copy())
        lay.cracks.append(LineString(pts))


def _car(rng, x, y, heading):
    color = tuple(int(c) for c in rng.choice([(200, 200, 205), (30, 30, 35), (150, 20, 25),
                                              (40, 60, 120), (220, 220, 220), (90, 90, 95)]))
    return Box(x, y, rng.uniform(4.2, 4.9), rng.uniform(1.7, 1.9), rng.uniform(1.4, 1.6),
               heading, "car", color)


def _furniture(lay, rng):
    x0, y0, x1, y1 = lay.bounds
    ry = lay.road_y
    lane_ys = [ry - LANE_W * 1.5, ry - LANE_W / 2, ry + LANE_W / 2, ry + LANE_W * 1.5]
    # Cars: some stand in both epochs (parked), most differ between flight and drive.
    n = max(2, int(lay.width / 12))
    parked = [_car(rng, rng.uniform(x0, x1), ry + side * (HALF_ROAD - 1.1), 0.0)
              for side in rng.choice([-1, 1], size=n // 3)]
    for target in (lay.ortho_cars, lay.lidar_cars):
        target.extend(parked)
        for _ in range(n):
            y = lane_ys[rng.integers(0, 4)] + rng.normal(0, 0.2)
            if target is lay.lidar_cars and abs(y - (ry - LANE_W / 2)) < 1.0:
                continue  # the survey vehicle drives in that lane
            car = _car(rng, rng.uniform(x0, x1), y, rng.normal(0, 0.03))
            if not any(car.footprint().intersects(c.footprint().buffer(0.5)) for c in target):
                target.append(car)
    for side in (-1, 1):
        wall_y = ry + side * (HALF_ROAD + SIDEWALK_W + 0.6)
        for a, b in _free_stretches(lay, HALF_ROAD + SIDEWALK_W + 0.6):
            lay.walls.append(Box((a + b) / 2, wall_y + side * 2.0, b - a, 4.0,
                                 rng.uniform(6, 15), 0.0, "wall", (160, 150, 140)))
        near_int = lambda x: any(abs(x - cx) < HALF_ROAD + SIDEWALK_W + 1  # noqa: E731
                                 for cx in lay.intersections)
        tx = x0 + rng.uniform(2, 6)
        while tx < x1:
            if not near_int(tx):
                ty = ry + side * (HALF_ROAD + 1.2)
                lay.trees.append(Tree(tx, ty, 0.15, rng.uniform(2.0, 3.2), rng.uniform(4.5, 6.0)))
            tx += rng.uniform(7, 11)
        px = x0 + rng.uniform(10, 20)
        while px < x1:
            if not near_int(px) and all(abs(px - t.x) > 1.5 for t in lay.trees):
                lay.poles.append(Pole(px, ry + side * (HALF_ROAD + 0.5), 0.12, 8.0))
            px += 25.0


def markings_union(lay):
    """All paint as one geometry (for masks and tests)."""
    return unary_union([m.geometry for m in lay.markings])
