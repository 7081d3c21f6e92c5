"""The scene as vector truth: markings with their class, the ground, and what stands on it.

Pure geometry in map coordinates; `ortho.py` paints it as a UAV image and `lidar.py` scans it
as an MLS drive, so both sensors see the same world.

Ground model. A corridor layout has a main road along x (`road_y`, `half_road`) and side roads
along y at `intersections` (each over `arm_spans`, the full height unless a T-junction stops
it), cambered 2 % off the main road's crown. A free layout (curve, roundabout) gives its paved
area as a polygon (`free_road`) and lies flat. Sidewalks stand a kerb higher everywhere else.
"""
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely import affinity
from shapely.geometry import box

LANE_W = 3.5
HALF_ROAD = 2 * LANE_W          # carriageway half width of the demo's four-lane road
SIDEWALK_W = 3.0
KERB_H = 0.15
LINE_W = 0.15
DASH_L, GAP_L = 4.0, 6.0
ROAD_Z = 20.0


@dataclass
class Marking:
    class_id: int                # 0: paint of no class (other_paint)
    geometry: object             # shapely Polygon/MultiPolygon, map coordinates (the truth)
    wear: float                  # 0 = fresh paint, 1 = worn away
    color: str = "white"         # white, yellow or red paint
    contrast: float = 1.0        # paint left at best, as a fraction of fresh paint
    missing: object = None       # pieces worn away entirely (not in the paint, still truth)
    kind: str = ""               # what was drawn (zebra, shark_teeth, ghost, …)

    @property
    def painted(self):
        """The paint the sensors see: the marking less its missing pieces."""
        return self.geometry if self.missing is None else self.geometry.difference(self.missing)


@dataclass
class Box:
    """An oriented box standing on the ground: cars, trucks, walls."""
    cx: float
    cy: float
    length: float
    width: float
    height: float
    heading: float               # radians, of the length axis
    kind: str                    # "car", "truck", "wall"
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
    half_road: float = HALF_ROAD
    lane_w: float = LANE_W
    lanes: int = 2               # per direction
    arm_spans: list = field(default_factory=list)  # (y_lo, y_hi) per side road; [] = full
    free_road: object = None     # paved polygon of a free layout (then no corridor)
    other_paint: list = field(default_factory=list)  # Markings of no class (class_id 0)
    ortho_people: list = field(default_factory=list)  # Poles standing for pedestrians
    lidar_people: list = field(default_factory=list)
    passes: list = field(default_factory=list)   # extra trajectories (a second drive)
    stalls: list = field(default_factory=list)   # (x, y) centres of parking stalls
    style: object = None         # the Style it was drawn with
    _prepared: object = field(default=None, repr=False)

    @property
    def bounds(self):
        x0, y0 = self.origin
        return (x0, y0, x0 + self.width, y0 + self.height)

    @property
    def paint(self):
        """Every piece of paint, bottom to top: unclassed paint (ghosts first), then markings."""
        return self.other_paint + self.markings

    def ground_height(self, x, y):
        """Ground z at map x, y: road surface with camber, sidewalks a kerb higher."""
        if self.free_road is not None:
            on_road = self.on_carriageway(x, y)
            return np.where(on_road, ROAD_Z, ROAD_Z + KERB_H)
        v = np.abs(np.asarray(y, dtype=float) - self.road_y)
        z = ROAD_Z - 0.02 * v                        # 2 % camber off the crown
        on_road = self.on_carriageway(x, y)
        return np.where(on_road, z, z + KERB_H)

    def road_plane(self):
        """(crown z, camber per metre) of the road surface."""
        if self.free_road is not None:
            return ROAD_Z, 0.0
        x = self.origin[0]
        crown = float(self.ground_height(x, self.road_y))
        return crown, crown - float(self.ground_height(x, self.road_y + 1.0))

    def on_carriageway(self, x, y):
        """True where (x, y) is on the paved road (main road or a side road)."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        if self.free_road is not None:
            if self._prepared is None:
                self._prepared = shapely.from_wkb(shapely.to_wkb(self.free_road))
                shapely.prepare(self._prepared)
            return shapely.contains_xy(self._prepared, x, y)
        inside = np.abs(y - self.road_y) <= self.half_road
        for k, cx in enumerate(self.intersections):
            arm = np.abs(x - cx) <= self.half_road
            if self.arm_spans:
                lo, hi = self.arm_spans[k]
                arm &= (y >= lo) & (y <= hi)
            inside |= arm
        return inside
