"""Mobile LiDAR drive over a synthetic scene, streamed to a LAZ file (LAS 1.4, point format 6).

Vehicle and scanner: the vehicle drives the layout's trajectory at 10 m/s. Two profile scanner
heads sit on a boom at its rear, 2.5 m above the road, each spinning a full circle in a vertical
plane yawed ±30° off cross-track (the usual "X" mounting): their scan lines cross the road
diagonally and see both faces of what stands beside it. Line rate and angular step follow from
the requested density: ground density 1–3 m beside the vehicle averages `density` pts/m² and
falls off with range by geometry alone.

Rays: every pulse is cast against the ground (two camber planes off the crown, sidewalks a kerb
higher, vertical kerb faces between them), oriented boxes (cars at drive time, walls), vertical
cylinders (poles, trunks) and ellipsoidal crowns that a pulse enters some way before it meets a
leaf. The nearest hit wins, so objects leave scan shadows behind them. One return per pulse,
range noise 1 cm, maximum range 50 m; points outside the scene's rectangle are dropped.

Intensity (uint16) = reflectance × incidence cosine × range falloff × log-normal noise. Asphalt
0.12 (a concrete road 0.28), repair patches a little darker or lighter, paint 0.45–0.75 by colour
times the paint left (`paint.coverage`; for the same seed, the wear the ortho shows), sidewalk
concrete, cars by their colour, walls, trunks, leaves, poles and pedestrians their own values.
The layout's style (style.LidarStyle) sets the sensor's character: fall-off range, the power
of the incidence cosine, scan-line striping, the heads' (or passes') gains and the intensity
scale (8, 12 or 16 bit); the demo's style is the numbers above at 16 bit. A second pass
(layout.passes) drives back along the other side and shares the density with the first.

Coordinates: points are made in true (ortho) coordinates; then x, y go through `misalignment`
(true → point cloud, what the POS error did) plus an optional drift growing along the drive;
z is kept.

Fields: `classification` stays 0 (never classified). The extra-bytes dimension `truth_class`
(uint8) holds the truth in ASPRS-like codes: 2 ground (road, sidewalk, kerb faces), 5 tree
(trunk and crown), 6 wall, 20 car or truck, 21 pole, 22 pedestrian. `scanner_channel` is the
head, `scan_angle` the head's rotation angle from nadir, `gps_time` seconds since the drive
began.
"""
import math
import os
from dataclasses import dataclass

import laspy
import numpy as np
import shapely

from ..atomic import atomic_path
from ..errors import InputError
from ..progress import NO_PROGRESS
from .model import KERB_H
from .paint import COLORS, coverage
from .style import LidarStyle

SPEED = 10.0                     # m/s
MOUNT_HEIGHT = 2.5               # heads above the road under the vehicle
HEAD_YAWS = (math.radians(30.0), math.radians(-30.0))   # heads share |yaw| (density formula)
MAX_RANGE = 50.0
RANGE_NOISE = 0.01
DENSITY_BAND = (1.0, 3.0)        # lateral offsets from the vehicle where `density` holds
CROWN_SQUASH = 0.8               # crown height / crown width
LEAF_FREE_PATH = 0.6             # mean path of a pulse inside a crown before it meets a leaf
FALLOFF_RANGE = 30.0             # range at which the echo has lost half its strength
INTENSITY_NOISE = 0.08           # sigma of the log-normal intensity noise
WALL_PIECE = 8.0                 # long walls are cut into pieces so ray culling stays tight

TRUTH = {"ground": 2, "tree": 5, "wall": 6, "car": 20, "pole": 21}
PERSON = 22                      # pedestrians (only in styles that place them)
REFLECTANCE = {"asphalt": 0.12, "concrete": 0.3, "kerb": 0.35, "wall": 0.45, "trunk": 0.25,
               "leaves": 0.4, "pole": 0.3, "person": 0.3, "concrete_road": 0.28}
PAINT = {COLORS["white"]: 0.75, COLORS["yellow"]: 0.6, COLORS["red"]: 0.45}
ROAD, SIDEWALK, KERB, OBJECT = 0, 1, 2, 3          # what a ray hit, for its reflectance


@dataclass(frozen=True)
class Scanner:
    line_rate: float             # rotations per second, each head
    pulses: int                  # pulses per rotation

    @property
    def step(self):
        return 2 * math.pi / self.pulses

    @property
    def pulse_rate(self):
        return self.line_rate * self.pulses * len(HEAD_YAWS)

    @classmethod
    def for_density(cls, density):
        """Settings whose ground density, averaged over DENSITY_BAND on both sides, is `density`.

        One head puts f·h / (v·dθ·cosψ·(h² + y²/cos²ψ)) points per m² on flat ground at lateral
        offset y; averaged over y0..y1 and summed over the heads that is
        n·f·[atan(y / (h·cosψ))] from y0 to y1 / ((y1 − y0)·v·dθ). The split between f and dθ
        makes the line gap equal the point gap in the band's middle (isotropic sampling).
        """
        h, c, n = MOUNT_HEIGHT, math.cos(HEAD_YAWS[0]), len(HEAD_YAWS)
        y0, y1 = DENSITY_BAND
        band = math.atan(y1 / (c * h)) - math.atan(y0 / (c * h))
        ratio = density * SPEED * (y1 - y0) / (n * band)          # f / dθ
        r = (y0 + y1) / 2 / c                                      # ground range, band middle
        product = SPEED * c * h / (h * h + r * r)                  # f · dθ
        pulses = max(16, round(2 * math.pi / math.sqrt(product / ratio)))
        return cls(ratio * 2 * math.pi / pulses, pulses)


def simulate_drive(layout, path, misalignment, crs_wkt="", density=4000.0, seed=0,
                   progress=NO_PROGRESS, chunk_seconds=0.25, drift=None):
    """Scan `layout` along its trajectory and write the points to `path` (.laz or .las).

    `misalignment` (core.transform.Affine) maps true coordinates to point-cloud coordinates;
    `drift` = (dx, dy) metres per 100 m driven is added on top. Memory is bounded by
    `chunk_seconds` of scanning. Returns a summary dict: points, bounds (file coordinates),
    truth_counts, density (measured beside the trajectory, pts/m²) and the scanner settings.
    """
    _check(layout, path, density, chunk_seconds)
    # a second pass (layout.passes) shares the density, so the cloud costs what one pass did
    tracks = [Track(line) for line in [layout.trajectory] + list(layout.passes)]
    scanner = Scanner.for_density(density / len(tracks))
    track = tracks[0]
    world = _World(layout, seed)
    probe = _DensityProbe(track, layout.bounds)
    counts = dict.fromkeys(TRUTH, 0)
    per_chunk = max(1, round(chunk_seconds * scanner.line_rate))
    shift = _Shift(misalignment, drift)
    header = _header(crs_wkt, shift.apply(*_centre(layout.bounds), 0.0))
    compress = os.fspath(path).lower().endswith(".laz")
    with atomic_path(path) as tmp:
        with laspy.open(tmp, mode="w", header=header, do_compress=compress,
                        laz_backend=laspy.LazBackend.Lazrs) as writer:
            start = 0.0
            for k, tr in enumerate(tracks):
                world.pass_gain = None if k == 0 and len(tracks) == 1 else \
                    world.look.head_gains[min(k, 1)]
                sub = progress.sub(k / len(tracks), (k + 1) / len(tracks))
                for pts in _drive(scanner, tr, layout, world, per_chunk, sub,
                                  (seed,) if k == 0 else (seed, k)):
                    pts.time += start
                    if k == 0:
                        probe.add(pts)
                    for name, code in TRUTH.items():
                        counts[name] += int(np.count_nonzero(pts.truth == code))
                    people = int(np.count_nonzero(pts.truth == PERSON))
                    if people:
                        counts["person"] = counts.get("person", 0) + people
                    writer.write_points(_record(writer.header, pts, shift))
                start += tr.length / SPEED
            progress.step(1.0)
        hdr = writer.header
    return {"points": int(hdr.point_count), "bounds": [float(v) for v in (*hdr.mins, *hdr.maxs)],
            "truth_counts": counts, "density": probe.density(),
            "density_requested": float(density), "line_rate_hz": scanner.line_rate,
            "pulses_per_line": scanner.pulses, "pulse_rate_hz": scanner.pulse_rate,
            "duration_s": sum(tr.length for tr in tracks) / SPEED, "passes": len(tracks)}


def _drive(scanner, track, layout, world, per_chunk, progress, prefix):
    """Points of one pass along `track`, chunk by chunk (true coordinates, time from 0)."""
    total = int(track.length / SPEED * scanner.line_rate)
    n_chunks = max(1, math.ceil(total / per_chunk))
    for i in range(n_chunks):
        progress.step(i / n_chunks)
        lines = _Lines(scanner, track, layout, i * per_chunk, min(total, (i + 1) * per_chunk))
        yield _scan(lines, world, np.random.default_rng([*prefix, i]))


def _check(layout, path, density, chunk_seconds):
    if not os.fspath(path).lower().endswith((".laz", ".las")):
        raise InputError(f"point cloud output {path} must end in .laz or .las")
    if not (math.isfinite(density) and density > 0):
        raise InputError(f"density {density} must be a positive number of points per m²")
    if not chunk_seconds > 0:
        raise InputError(f"chunk_seconds {chunk_seconds} must be positive")
    if layout.trajectory is None or layout.trajectory.length <= 0:
        raise InputError("the layout has no trajectory to drive; build it with make_layout")


def _centre(bounds):
    x0, y0, x1, y1 = bounds
    return (x0 + x1) / 2, (y0 + y1) / 2


def _runs(starts, counts):
    """starts[i], starts[i] + 1, … (counts[i] values) for every i, concatenated."""
    offsets = np.repeat(starts - np.cumsum(counts) + counts, counts)
    return offsets + np.arange(offsets.size)


# --- the drive -----------------------------------------------------------------------------

class Track:
    """Position and direction at distance s along the trajectory polyline."""

    def __init__(self, line):
        xy = np.asarray(line.coords, dtype=float)[:, :2]
        step = np.diff(xy, axis=0)
        seg = np.hypot(step[:, 0], step[:, 1])
        keep = seg > 1e-9
        self.start = xy[:-1][keep]
        self.unit = step[keep] / seg[keep, None]
        self.s = np.concatenate([[0.0], np.cumsum(seg[keep])])
        self.length = float(self.s[-1])

    def at(self, s):
        """(positions (n, 2), unit directions (n, 2)) at distances `s`."""
        k = np.clip(np.searchsorted(self.s, s, side="right") - 1, 0, len(self.unit) - 1)
        return self.start[k] + (s - self.s[k])[:, None] * self.unit[k], self.unit[k]


class _Lines:
    """Scan lines (rotations) k0..k1 of every head, and their pulses as rays.

    Rays are laid out line by line: pulse j of line L has index L·pulses + j and, for head h,
    points θ = (j + h/n_heads)·dθ from nadir, turning from down through the plane's horizontal
    direction u, up, and down again. The head moves on during a line, so each pulse has its own
    origin and time.
    """

    def __init__(self, scanner, track, layout, k0, k1):
        n_heads = len(HEAD_YAWS)
        self.scanner = scanner
        k = np.repeat(np.arange(k0, k1), n_heads)
        self.head = np.tile(np.arange(n_heads), k1 - k0)
        self.time = (k + self.head / n_heads) / scanner.line_rate
        self.start, self.along = track.at(SPEED * self.time)
        yaw = np.asarray(HEAD_YAWS)[self.head]
        cy, sy = np.cos(yaw), np.sin(yaw)
        a = self.along
        # plane direction u = cos(yaw)·left + sin(yaw)·forward, left = (−a_y, a_x)
        self.u = np.stack([-cy * a[:, 1] + sy * a[:, 0], cy * a[:, 0] + sy * a[:, 1]], axis=1)
        self.z = layout.ground_height(self.start[:, 0], self.start[:, 1]) + MOUNT_HEIGHT
        line_travel = SPEED / scanner.line_rate
        self.mid = self.start + 0.5 * line_travel * a   # where culling looks from
        self.margin = 0.5 * line_travel + 0.05          # the head moves this much either way
        self._make_rays()

    def _make_rays(self):
        n, n_heads = self.scanner.pulses, len(HEAD_YAWS)
        frac = np.arange(n) / n
        theta = (np.arange(n)[None, :] + np.arange(n_heads)[:, None] / n_heads) * self.scanner.step
        sin, cos = np.sin(theta)[self.head], np.cos(theta)[self.head]
        travel = SPEED * frac[None, :] / self.scanner.line_rate
        self.o = np.stack([self.start[:, 0, None] + travel * self.along[:, 0, None],
                           self.start[:, 1, None] + travel * self.along[:, 1, None],
                           np.broadcast_to(self.z[:, None], sin.shape)]).reshape(3, -1)
        self.d = np.stack([sin * self.u[:, 0, None], sin * self.u[:, 1, None],
                           -cos]).reshape(3, -1)
        self.sin_theta = sin.ravel()
        self.down = np.flatnonzero(cos.ravel() > 0)
        self.ray_time = (self.time[:, None] + frac[None, :] / self.scanner.line_rate).ravel()
        self.theta = ((theta + np.pi) % (2 * np.pi) - np.pi)[self.head].ravel()

    def bbox(self):
        """xy box around everything these lines can reach."""
        lo, hi = self.start.min(axis=0), self.start.max(axis=0)
        reach = MAX_RANGE + 2 * self.margin
        return lo[0] - reach, lo[1] - reach, hi[0] + reach, hi[1] + reach


# --- what the rays meet --------------------------------------------------------------------

class _Ground:
    """The layout's ground as pieces a ray can be intersected with exactly.

    Crown height and camber come from `layout.ground_height`; the sidewalk is KERB_H higher
    wherever `on_carriageway` is false, with vertical kerb faces on the carriageway's edges.
    """

    def __init__(self, layout):
        self.layout = layout
        self.crown, self.camber = layout.road_plane()
        ry, h = layout.road_y, layout.half_road
        # (axis, position, direction towards the carriageway); a free layout's kerbs are not
        # axis-aligned: pulses that would meet their faces find no ground there instead
        self.faces = []
        if layout.free_road is None:
            self.faces = [(1, ry - h, 1.0), (1, ry + h, -1.0)]
            for cx in layout.intersections:
                self.faces += [(0, cx - h, 1.0), (0, cx + h, -1.0)]

    def hit(self, o, d, bbox):
        """(t, incidence cosine, material) of each ray's first ground hit; t = inf for none."""
        best = self._levels(o, d)
        x0, y0, x1, y1 = bbox
        for axis, pos, inward in self.faces:
            if (x0 <= pos <= x1) if axis == 0 else (y0 <= pos <= y1):
                self._face(o, d, axis, pos, inward, best)
        return best

    def _levels(self, o, d):
        # Each level (road, sidewalk) is a ridge: the lower of two camber planes. A descending
        # ray is under the ridge once it is under both planes, at the later of its crossings.
        k = self.camber
        off = o[1] - self.layout.road_y
        den_lo, den_hi = d[2] - k * d[1], d[2] + k * d[1]       # planes for y below, above crown
        t_lo = (self.crown + k * off - o[2]) / den_lo
        t_hi = (self.crown - k * off - o[2]) / den_hi
        down = (den_lo < 0) & (den_hi < 0)
        norm = math.sqrt(1.0 + k * k)
        n = o.shape[1]
        best = np.full(n, np.inf), np.zeros(n), np.full(n, SIDEWALK, np.int8)
        # the sidewalk level comes first along a ray; where that point is on the carriageway
        # the ray goes on down to the road level
        sw_lo, sw_hi = t_lo + KERB_H / den_lo, t_hi + KERB_H / den_hi
        t = np.maximum(sw_lo, sw_hi)
        on = self.layout.on_carriageway(o[0] + t * d[0], o[1] + t * d[1])
        cand = np.flatnonzero(~on & down)
        _keep(best, cand, t[cand], _facing(sw_lo, sw_hi, den_lo, den_hi, cand) / norm, SIDEWALK)
        cand = np.flatnonzero(on & down)
        t = np.maximum(t_lo[cand], t_hi[cand])
        ok = self.layout.on_carriageway(o[0][cand] + t * d[0][cand], o[1][cand] + t * d[1][cand])
        cand, t = cand[ok], t[ok]
        _keep(best, cand, t, _facing(t_lo, t_hi, den_lo, den_hi, cand) / norm, ROAD)
        return best

    def _face(self, o, d, axis, pos, inward, best):
        t = (pos - o[axis]) / d[axis]
        cand = np.flatnonzero((t > 0) & (t < best[0]))
        t = t[cand]
        p = [o[0][cand] + t * d[0][cand], o[1][cand] + t * d[1][cand]]
        rise = o[2][cand] + t * d[2][cand] - (
            self.crown - self.camber * np.abs(p[1] - self.layout.road_y))
        inner, outer = list(p), list(p)
        inner[axis] = p[axis] + 0.01 * inward
        outer[axis] = p[axis] - 0.01 * inward
        ok = ((rise >= 0) & (rise <= KERB_H) & self.layout.on_carriageway(*inner)
              & ~self.layout.on_carriageway(*outer))
        _keep(best, cand[ok], t[ok], np.abs(d[axis][cand[ok]]), KERB)


def _facing(t_lo, t_hi, den_lo, den_hi, idx):
    """|d·n| (unnormalised) of the camber plane crossed last, for rays `idx`."""
    return np.abs(np.where(t_lo[idx] > t_hi[idx], den_lo[idx], den_hi[idx]))


def _keep(best, idx, t, cos, material):
    """Record hits `t` of rays `idx` (known to be nearer than what was there)."""
    best[0][idx] = t
    best[1][idx] = cos
    best[2][idx] = material


@dataclass
class _Kind:
    """Objects of one shape: parameters per object, bounding spheres, truth and reflectance."""
    hit: object                  # hit(o, d, params per pair, rng) → (t, incidence cosine)
    params: dict
    centre: np.ndarray           # (n, 3)
    radius: np.ndarray
    truth: np.ndarray
    refl: np.ndarray

    def near(self, bbox):
        """Indices of the objects whose bounding sphere reaches into `bbox`."""
        x0, y0, x1, y1 = bbox
        c, r = self.centre, self.radius
        return np.flatnonzero((c[:, 0] + r >= x0) & (c[:, 0] - r <= x1)
                              & (c[:, 1] + r >= y0) & (c[:, 1] - r <= y1))


def _base_z(layout, box):
    # stand on the footprint's lowest corner, so no gap opens on a cambered road
    corners = np.asarray(box.footprint().exterior.coords)
    return float(np.min(layout.ground_height(corners[:, 0], corners[:, 1]))) + box.z0


def _pieces(box):
    """(cx, cy, length) of a long box cut into pieces of at most WALL_PIECE along its length."""
    n = max(1, math.ceil(box.length / WALL_PIECE))
    step = box.length / n
    ca, sa = math.cos(box.heading), math.sin(box.heading)
    for k in range(n):
        off = (k + 0.5) * step - box.length / 2
        yield box.cx + off * ca, box.cy + off * sa, step


def _box_kind(layout):
    rows = [(b.cx, b.cy, b.length, b, TRUTH["car"], 0.08 + 0.5 * np.mean(b.color) / 255)
            for b in layout.lidar_cars]
    rows += [(cx, cy, length, wall, TRUTH["wall"], REFLECTANCE["wall"])
             for wall in layout.walls for cx, cy, length in _pieces(wall)]
    cx, cy, length = (np.array([r[k] for r in rows], float) for k in range(3))
    hw = np.array([r[3].width / 2 for r in rows], float)
    h = np.array([r[3].height for r in rows], float)
    z0 = np.array([_base_z(layout, r[3]) for r in rows], float)
    heading = np.array([r[3].heading for r in rows], float)
    params = {"cx": cx, "cy": cy, "z0": z0, "hl": length / 2, "hw": hw, "h": h,
              "cos": np.cos(heading), "sin": np.sin(heading)}
    return _Kind(_hit_box, params, np.stack([cx, cy, z0 + h / 2], axis=1).reshape(-1, 3),
                 np.sqrt((length / 2) ** 2 + hw ** 2 + (h / 2) ** 2),
                 np.array([r[4] for r in rows], np.uint8), np.array([r[5] for r in rows]))


def _cylinder_kind(layout):
    rows = [(p.x, p.y, p.radius, p.height, TRUTH["pole"], REFLECTANCE["pole"])
            for p in layout.poles]
    rows += [(t.x, t.y, t.trunk_r, t.crown_z, TRUTH["tree"], REFLECTANCE["trunk"])
             for t in layout.trees]
    rows += [(p.x, p.y, p.radius, p.height, PERSON, REFLECTANCE["person"])
             for p in layout.lidar_people]
    x, y, r, height, truth, refl = np.array(rows, float).reshape(-1, 6).T
    z0 = layout.ground_height(x, y)
    params = {"x": x, "y": y, "r": r, "z0": z0, "z1": z0 + height}
    return _Kind(_hit_cylinder, params, np.stack([x, y, z0 + height / 2], axis=1),
                 np.sqrt(r ** 2 + (height / 2) ** 2), truth.astype(np.uint8), refl)


def _crown_kind(layout):
    x, y, r, above = np.array([(t.x, t.y, t.crown_r, t.crown_z) for t in layout.trees],
                              float).reshape(-1, 4).T
    z = layout.ground_height(x, y) + above
    return _Kind(_hit_crown, {"x": x, "y": y, "z": z, "r": r}, np.stack([x, y, z], axis=1), r,
                 np.full(len(x), TRUTH["tree"], np.uint8), np.full(len(x), REFLECTANCE["leaves"]))


def _hit_box(o, d, p, rng):
    """Slab test in the box's own frame; the face crossed last on entry gives the normal."""
    c, s = p["cos"], p["sin"]
    rx, ry = o[0] - p["cx"], o[1] - p["cy"]
    origin = (c * rx + s * ry, -s * rx + c * ry, o[2])
    direction = (c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2])
    lows = (-p["hl"], -p["hw"], p["z0"])
    highs = (p["hl"], p["hw"], p["z0"] + p["h"])
    near = np.full(len(c), -np.inf)
    far = np.full(len(c), np.inf)
    cos = np.zeros(len(c))
    for oo, dd, lo, hi in zip(origin, direction, lows, highs):
        t1, t2 = (lo - oo) / dd, (hi - oo) / dd
        enter = np.minimum(t1, t2)
        later = enter > near
        cos[later] = np.abs(dd[later])
        near = np.where(later, enter, near)
        far = np.minimum(far, np.maximum(t1, t2))
    return np.where((near <= far) & (near > 0), near, np.inf), cos


def _hit_cylinder(o, d, p, rng):
    """Vertical cylinder between z0 and z1 (its side only: no pulse sees a pole's top)."""
    px, py = o[0] - p["x"], o[1] - p["y"]
    a = d[0] ** 2 + d[1] ** 2
    b = px * d[0] + py * d[1]
    disc = b * b - a * (px * px + py * py - p["r"] ** 2)
    t = (-b - np.sqrt(disc)) / a
    z = o[2] + t * d[2]
    ok = (disc >= 0) & (t > 0) & (z >= p["z0"]) & (z <= p["z1"])
    cos = np.abs((px + t * d[0]) * d[0] + (py + t * d[1]) * d[1]) / p["r"]
    return np.where(ok, t, np.inf), cos


def _hit_crown(o, d, p, rng):
    """Ellipsoidal crown the pulse enters and travels an exponential distance in to a leaf."""
    k = 1.0 / CROWN_SQUASH                      # stretch z so the crown becomes a sphere
    px, py, pz = o[0] - p["x"], o[1] - p["y"], (o[2] - p["z"]) * k
    dz = d[2] * k
    a = d[0] ** 2 + d[1] ** 2 + dz ** 2
    b = px * d[0] + py * d[1] + pz * dz
    disc = b * b - a * (px * px + py * py + pz * pz - p["r"] ** 2)
    root = np.sqrt(disc)
    t_in, t_out = (-b - root) / a, (-b + root) / a
    t = np.maximum(t_in, 0.0) + rng.exponential(LEAF_FREE_PATH, len(a))
    ok = (disc > 0) & (t < t_out)
    return np.where(ok, t, np.inf), rng.uniform(0.2, 1.0, len(a))   # leaves face every way


class _Cells:
    """Points bucketed in square cells, so a polygon looks at the points of its own cells only."""

    def __init__(self, x, y):
        self.x, self.y = x, y
        self.x0, self.y0 = (float(x.min()), float(y.min())) if len(x) else (0.0, 0.0)
        w, h = (float(x.max()) - self.x0, float(y.max()) - self.y0) if len(x) else (0.0, 0.0)
        self.size = max(1.0, math.sqrt((w + 2) * (h + 2) / 60000))
        self.cols, self.rows = int(w / self.size) + 1, int(h / self.size) + 1
        col = ((x - self.x0) / self.size).astype(np.int64)
        row = ((y - self.y0) / self.size).astype(np.int64)
        # a chunk's points fit 16-bit cell keys, which numpy sorts by radix (fast)
        small = self.cols * self.rows <= 1 << 16
        keys = (row * self.cols + col).astype(np.uint16 if small else np.int64)
        self.order = np.argsort(keys, kind="stable")
        self.keys = keys[self.order]

    def within(self, xmin, ymin, xmax, ymax):
        """Indices of the points in the cells that the box touches."""
        c0, c1 = (int(np.clip((v - self.x0) // self.size, -1, self.cols)) for v in (xmin, xmax))
        r0, r1 = (int(np.clip((v - self.y0) // self.size, -1, self.rows)) for v in (ymin, ymax))
        c0, r0, c1, r1 = max(c0, 0), max(r0, 0), min(c1, self.cols - 1), min(r1, self.rows - 1)
        if c0 > c1 or r0 > r1:
            return np.zeros(0, np.int64)
        rows = np.arange(r0, r1 + 1) * self.cols
        lo = np.searchsorted(self.keys, rows + c0)
        hi = np.searchsorted(self.keys, rows + c1, side="right")
        return self.order[_runs(lo, hi - lo)]


class _Polygons:
    """Which of a list of polygons holds each point: the last one, as later paint covers."""

    def __init__(self, geoms):
        # private prepared copies: the layout's geometries stay as they are
        self.geoms = shapely.from_wkb(shapely.to_wkb(np.array(geoms, dtype=object)))
        shapely.prepare(self.geoms)
        self.bounds = shapely.bounds(self.geoms).reshape(-1, 4)

    def which(self, cells):
        """Polygon index per point of `cells`, −1 outside every polygon."""
        out = np.full(len(cells.x), -1, np.int32)
        for i, box in enumerate(self.bounds):
            cand = cells.within(*box)
            inside = shapely.contains_xy(self.geoms[i], cells.x[cand], cells.y[cand])
            out[cand[inside]] = i
        return out


class _World:
    """Everything a pulse can meet, and the reflectance of the road where it lands."""

    def __init__(self, layout, seed):
        self.bounds = layout.bounds
        self.seed = seed                # wear pattern: the ortho's for the same seed
        self.ground = _Ground(layout)
        self.kinds = [k for k in (_box_kind(layout), _cylinder_kind(layout), _crown_kind(layout))
                      if len(k.radius)]
        paint = layout.paint
        self.marks = _Polygons([m.painted for m in paint])
        self.wear = np.array([m.wear for m in paint], float)
        self.paint = np.array([PAINT[COLORS[m.color]] for m in paint], float)
        self.contrast = np.array([m.contrast for m in paint], float)
        style = getattr(layout, "style", None)
        self.look = style.lidar if style is not None else LidarStyle()
        self.pass_gain = None           # set per pass when the drive has several
        concrete = style is not None and style.surface.material == "concrete"
        self.road = REFLECTANCE["concrete_road" if concrete else "asphalt"]
        patches = [(g, tone) for g, tone in layout.patches if not g.is_empty]
        self.patches = _Polygons([g for g, _ in patches])
        self.tone = np.array([tone for _, tone in patches], float)

    def road_reflectance(self, x, y):
        cells = _Cells(x, y)
        refl = np.full(len(x), self.road)
        k = self.patches.which(cells)
        on = k >= 0
        refl[on] *= 1.0 + 2.0 * self.tone[k[on]]
        m = self.marks.which(cells)
        on = m >= 0
        left = coverage(self.wear[m[on]], x[on], y[on], self.seed)
        if np.any(self.contrast != 1.0):
            left = left * self.contrast[m[on]]
        refl[on] += left * (self.paint[m[on]] - refl[on])
        return refl


# --- one chunk: cast, pick the nearest hit, make points --------------------------------------

def _candidates(lines, kind, idx):
    """(ray, object, reach) for rays whose angle falls on an object's bounding sphere.

    A line's pulses lie in a vertical plane; a sphere meeting that plane covers an interval of
    rotation angles, hence a run of pulse indices. `reach` is a lower bound of the range at
    which the ray can meet the object.
    """
    sc = lines.scanner
    n, n_heads = sc.pulses, len(HEAD_YAWS)
    c = kind.centre[idx]
    px = c[None, :, 0] - lines.mid[:, 0, None]
    py = c[None, :, 1] - lines.mid[:, 1, None]
    pz = c[None, :, 2] - lines.z[:, None]
    ux, uy = lines.u[:, 0, None], lines.u[:, 1, None]
    off = px * uy - py * ux                      # distance from the line's plane
    radius = kind.radius[idx][None, :] + lines.margin
    inplane = np.sqrt(np.maximum(radius ** 2 - off ** 2, 0.0))
    a = px * ux + py * uy
    rho = np.hypot(a, pz)
    li, oi = np.nonzero((np.abs(off) < radius) & (rho - inplane < MAX_RANGE))
    a, pz, rho, inplane = a[li, oi], pz[li, oi], rho[li, oi], inplane[li, oi]
    centre = np.arctan2(a, -pz)
    half = np.where(rho <= inplane, np.pi, np.arcsin(np.minimum(inplane / rho, 1.0)))
    phase = lines.head[li] / n_heads
    first = np.ceil((centre - half) / sc.step - phase).astype(np.int64)
    last = np.floor((centre + half) / sc.step - phase).astype(np.int64)
    count = np.clip(last - first + 1, 0, n)
    ray = np.repeat(li, count) * n + _runs(first, count) % n
    reach = np.repeat(rho - inplane - lines.margin, count)
    return ray, idx[np.repeat(oi, count)], reach


def _cast(lines, world, rng):
    """Nearest hit of every ray: t (inf for none), cosine, material, truth, reflectance."""
    # misses are infinities and NaNs by design (parallel rays, negative discriminants)
    with np.errstate(divide="ignore", invalid="ignore"):
        return _cast_all(lines, world, rng)


def _cast_all(lines, world, rng):
    m = lines.o.shape[1]
    t = np.full(m, np.inf)
    cos = np.zeros(m)
    material = np.full(m, -1, np.int8)
    truth = np.zeros(m, np.uint8)
    refl = np.zeros(m)
    g = lines.down
    bbox = lines.bbox()
    t[g], cos[g], material[g] = world.ground.hit(lines.o[:, g], lines.d[:, g], bbox)
    truth[g] = TRUTH["ground"]
    for kind in world.kinds:
        ray, obj, reach = _candidates(lines, kind, kind.near(bbox))
        keep = reach < t[ray]                   # rays that end before the object never see it
        ray, obj = ray[keep], obj[keep]
        tk, ck = kind.hit(lines.o[:, ray], lines.d[:, ray],
                          {k: v[obj] for k, v in kind.params.items()}, rng)
        best = _nearest(ray, tk)
        best = best[tk[best] < t[ray[best]]]
        r, obj = ray[best], obj[best]
        t[r], cos[r], truth[r], refl[r] = tk[best], ck[best], kind.truth[obj], kind.refl[obj]
        material[r] = OBJECT
    return t, cos, material, truth, refl


def _nearest(ray, t):
    """Indices of the nearest finite hit of each ray among (ray, t) pairs."""
    hit = np.flatnonzero(t < np.inf)
    order = hit[np.lexsort((t[hit], ray[hit]))]
    first = np.ones(len(order), bool)
    first[1:] = ray[order][1:] != ray[order][:-1]
    return order[first]


@dataclass
class _Points:
    x: np.ndarray                # true coordinates
    y: np.ndarray
    z: np.ndarray
    intensity: np.ndarray
    time: np.ndarray
    theta: np.ndarray
    head: np.ndarray
    truth: np.ndarray
    reach: np.ndarray            # signed horizontal distance from the head along u


def _scan(lines, world, rng):
    """Points of one chunk, in true coordinates."""
    t, cos, material, truth, refl = _cast(lines, world, rng)
    ray = np.flatnonzero(t < MAX_RANGE)
    t, cos, material, truth, refl = t[ray], cos[ray], material[ray], truth[ray], refl[ray]
    noisy = t + RANGE_NOISE * rng.standard_normal(len(ray), dtype=np.float32)
    x, y, z = (lines.o[k][ray] + noisy * lines.d[k][ray] for k in range(3))
    x0, y0, x1, y1 = world.bounds
    inside = np.flatnonzero((x >= x0) & (x <= x1) & (y >= y0) & (y <= y1))
    ray, x, y, z, noisy = ray[inside], x[inside], y[inside], z[inside], noisy[inside]
    t, cos, material, truth, refl = (v[inside] for v in (t, cos, material, truth, refl))
    road = material == ROAD
    refl[road] = world.road_reflectance(x[road], y[road])
    refl[material == SIDEWALK] = REFLECTANCE["concrete"]
    refl[material == KERB] = REFLECTANCE["kerb"]
    look = world.look
    if look.incidence_power != 1.0:
        cos = cos ** look.incidence_power
    echo = refl * cos / (1.0 + (t / look.falloff_range) ** 2)
    echo *= np.exp(INTENSITY_NOISE * rng.standard_normal(len(ray), dtype=np.float32))
    line = ray // lines.scanner.pulses
    if look.striping > 0:          # each scan line's gain wanders a little (calibration)
        echo *= np.exp(look.striping * rng.standard_normal(len(lines.head)))[line]
    gains = look.head_gains if world.pass_gain is None else (world.pass_gain,) * 2
    if gains != (1.0, 1.0):
        echo *= np.asarray(gains, float)[lines.head[line]]
    full = (1 << look.intensity_bits) - 1     # the sensor's intensity scale
    intensity = np.round(np.clip(echo, 0.0, 1.0) * full).astype(np.uint16)
    return _Points(x, y, z, intensity, lines.ray_time[ray], lines.theta[ray],
                   lines.head[line], truth, noisy * lines.sin_theta[ray])


class _DensityProbe:
    """Ground points per m² in DENSITY_BAND on both sides of the vehicle, per metre driven.

    The median over the metres whose band lies inside the scene is robust to cars that occlude
    a few metres of it.
    """

    def __init__(self, track, bounds):
        n = int(track.length) + 1
        self.counts = np.zeros(n, np.int64)
        centre, _ = track.at(np.arange(n) + 0.5)
        x0, y0, x1, y1 = bounds
        m = DENSITY_BAND[1]
        self.valid = ((centre[:, 0] >= x0 + m) & (centre[:, 0] <= x1 - m)
                      & (centre[:, 1] >= y0 + m) & (centre[:, 1] <= y1 - m))

    def add(self, pts):
        # a point lies `reach` along its scan plane, which is yawed off cross-track
        ground = pts.truth == TRUTH["ground"]
        yaw = np.asarray(HEAD_YAWS)[pts.head[ground]]
        reach = pts.reach[ground]
        lateral = np.abs(reach * np.cos(yaw))
        lo, hi = DENSITY_BAND
        band = (lateral >= lo) & (lateral < hi)
        along = SPEED * pts.time[ground][band] + reach[band] * np.sin(yaw[band])
        k = np.floor(along).astype(np.int64)
        k = k[(k >= 0) & (k < len(self.counts))]
        self.counts += np.bincount(k, minlength=len(self.counts))

    def density(self):
        if not self.valid.any():
            return 0.0
        area = 2 * (DENSITY_BAND[1] - DENSITY_BAND[0])     # both sides, one metre along
        return float(np.median(self.counts[self.valid])) / area


# --- output --------------------------------------------------------------------------------

class _Shift:
    """True → point-cloud coordinates: the misalignment, then drift growing with distance."""

    def __init__(self, misalignment, drift):
        self.affine = misalignment
        self.drift = (0.0, 0.0) if drift is None else tuple(float(v) for v in drift)

    def apply(self, x, y, driven):
        sx, sy = self.affine.apply(x, y)
        return sx + self.drift[0] * driven / 100.0, sy + self.drift[1] * driven / 100.0


def _header(crs_wkt, centre):
    header = laspy.LasHeader(point_format=6, version="1.4")
    header.add_extra_dim(laspy.ExtraBytesParams(
        name="truth_class", type=np.uint8, description="2grd 5tree 6wall 20car 21pole"))
    header.scales = np.array([0.001, 0.001, 0.001])
    header.offsets = np.array([round(float(centre[0])), round(float(centre[1])), 0.0])
    header.generating_software = "semreg synthetic MLS"
    if crs_wkt:
        header.vlrs.append(laspy.vlrs.known.WktCoordinateSystemVlr(crs_wkt))
        header.global_encoding.wkt = True
    return header


def _record(header, pts, shift):
    rec = laspy.ScaleAwarePointRecord.zeros(len(pts.x), header=header)
    rec.x, rec.y = shift.apply(pts.x, pts.y, SPEED * pts.time)
    rec.z = pts.z
    rec.intensity = pts.intensity
    one = np.ones(len(pts.x), np.uint8)
    rec.return_number = one
    rec.number_of_returns = one
    rec.scanner_channel = pts.head
    rec.scan_angle = np.round(np.degrees(pts.theta) / 0.006).astype(np.int16)
    rec.gps_time = pts.time
    rec.point_source_id = one
    rec.truth_class = pts.truth
    return rec
