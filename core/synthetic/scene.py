"""One call that writes a whole synthetic scene with its truth to a folder.

Files (names fixed, so tests, the demo and the bench find them):
  markings_truth.gpkg      marking polygons with their class (the vector truth)
  other_paint.gpkg         paint of no class (give-way teeth, stall lines, hatching, ghosts)
  ortho.tif                UAV RGB orthophoto
  pointcloud.laz           MLS drive, misaligned by a known affine (+ optional drift)
  truth_transform.json     the affine that maps the point cloud back onto the ortho
  control_points.gpkg      marking corners in both systems (DESIGN.md schema), + .points
  scene.json               parameters, file list and the misalignment, for the record
"""
import math
import os
from dataclasses import asdict, dataclass

import numpy as np
from shapely.geometry import Point

from ..atomic import write_json
from ..classes import BY_ID
from ..controlpoints import ControlPoint, write_gpkg, write_points_file
from ..progress import NO_PROGRESS
from ..raster_io import crs_wkt as to_wkt
from ..transform import Affine, write_transform_json
from ..vector_io import write_layer
from .layout import DEPTH, make_layout
from .lidar import simulate_drive
from .ortho import render_ortho
from .style import LAYOUTS, Style, check_layout, draw_style

FILES = {"markings": "markings_truth.gpkg", "other_paint": "other_paint.gpkg",
         "ortho": "ortho.tif", "pointcloud": "pointcloud.laz",
         "truth": "truth_transform.json", "control_points": "control_points.gpkg",
         "points": "control_points.points", "scene": "scene.json"}


@dataclass
class SceneParams:
    seed: int = 0
    length: float = 80.0            # metres of main road
    cell: float = 0.02              # ortho GSD, metres
    crs: str = "EPSG:3826"          # TWD97 / TM2 zone 121, as in the paper
    origin: tuple = (250000.0, 2650000.0)
    density: float = 4000.0         # MLS points per m² beside the vehicle
    shift_max: float = 1.0          # metres
    rotation_max: float = 2.0       # degrees
    scale_max_ppm: float = 3000.0   # a few per mille
    drift_per_100m: tuple = (0.0, 0.0)
    n_control: int = 15
    picking_noise: float = 0.005    # metres, standard deviation per axis and end
    # fixed misalignment instead of a random one (each None: drawn from the seed)
    shift: tuple = None             # (dx, dy) metres
    rotation_deg: float = None
    scale: float = None
    # the world's variety (style.py): off, the demo's one style; on, drawn per seed
    randomize: bool = False
    layout: str = None              # a name of style.LAYOUTS, "random", or None (four_way)
    width: float = None             # metres across the main road (None: 64)
    # affine parts beyond a similarity (None: 0, or drawn when randomize is on)
    aniso_max_ppm: float = None     # largest |scale_x − scale_y|, ppm
    shear_max: float = None         # largest shear k of A = R·[[sx, k], [0, sy]]
    scale_xy: tuple = None          # fixed (scale_x, scale_y) instead of a draw
    shear: float = None             # fixed shear

    @classmethod
    def test(cls, seed=0, **kw):
        """A unit-test scene: seconds to make, a few hundred thousand points (randomized ones
        40 × 40 m)."""
        small = {"width": 40.0} if kw.get("randomize") else {}
        return cls(**{"seed": seed, "length": 40.0, "cell": 0.04, "density": 300.0, **small,
                      **kw})

    def style(self):
        """The Style this scene is drawn with."""
        if self.randomize:
            return draw_style(self.seed, self.layout or "random")
        if self.layout in (None, "four_way"):
            return Style()
        if self.layout == "random":
            rng = np.random.default_rng([self.seed, 1315])
            return Style(layout=LAYOUTS[rng.integers(len(LAYOUTS))])
        return Style(layout=check_layout(self.layout))


RANDOM_ANISO_PPM = 2000.0           # randomized scenes: x and y scales differ up to 2 per mille
RANDOM_SHEAR = 0.002                # and shear up to 0.002 (0.11°)


def random_scene_params(seed, **overrides):
    """A randomized scene: layout, marking standard, surface, occluders, sensors and an affine
    misalignment all drawn from the seed. 40 × 40 m at 2 cm unless overridden, e.g.
    random_scene_params(3, layout="four_way", rotation_max=30.0, shift_max=3.0)."""
    base = {"seed": seed, "randomize": True, "layout": "random", "length": 40.0, "width": 40.0,
            "cell": 0.02, "density": 2000.0}
    return SceneParams(**{**base, **overrides})


def misalignment(params, center):
    """The POS error drawn from the seed: true (ortho) coordinates → point-cloud coordinates.

    A similarity (shift, rotation, scale) unless the parameters ask for different x and y
    scales or shear (aniso_max_ppm, shear_max, scale_xy, shear; randomize draws them): then
    the affine A = R(θ)·[[sx, k], [0, sy]] about the scene centre, as Affine.decompose reads it.
    """
    rng = np.random.default_rng([params.seed, 1])
    heading = rng.uniform(0, 2 * math.pi)
    length = params.shift_max * rng.uniform(0.5, 1.0)
    drawn = (length * math.cos(heading), length * math.sin(heading),
             rng.uniform(-1, 1) * params.rotation_max,
             1.0 + rng.uniform(-1, 1) * params.scale_max_ppm * 1e-6)
    tx, ty = params.shift if params.shift is not None else drawn[:2]
    rotation = params.rotation_deg if params.rotation_deg is not None else drawn[2]
    scale = params.scale if params.scale is not None else drawn[3]
    sx, sy, k = _anisotropy(params, scale)
    if (sx, sy, k) == (scale, scale, 0.0):
        return Affine.similarity(scale, rotation, tx, ty, about=center)
    return _affine(sx, sy, k, rotation, tx, ty, center)


def _anisotropy(params, scale):
    """(scale_x, scale_y, shear): the scale split between the axes, and the shear."""
    rng = np.random.default_rng([params.seed, 3])   # its own stream: the draws above stay put
    aniso = params.aniso_max_ppm
    shear_max = params.shear_max
    if aniso is None:
        aniso = RANDOM_ANISO_PPM if params.randomize else 0.0
    if shear_max is None:
        shear_max = RANDOM_SHEAR if params.randomize else 0.0
    split = rng.uniform(-0.5, 0.5) * aniso * 1e-6
    sx, sy = (scale * (1 + split), scale * (1 - split)) if aniso else (scale, scale)
    k = float(rng.uniform(-1, 1) * shear_max) if shear_max else 0.0
    if params.scale_xy is not None:
        sx, sy = (float(v) for v in params.scale_xy)
    if params.shear is not None:
        k = float(params.shear)
    return sx, sy, k


def _affine(sx, sy, k, rotation_deg, tx, ty, about):
    r = math.radians(rotation_deg)
    rot = np.array([[math.cos(r), -math.sin(r)], [math.sin(r), math.cos(r)]])
    lin = rot @ np.array([[sx, k], [0.0, sy]])
    c = np.asarray(about, float)
    off = c - lin @ c + (tx, ty)
    return Affine.from_matrix(np.column_stack([lin, off]))


def generate_scene(folder, params=None, progress=NO_PROGRESS):
    """Write every file of a scene into `folder`; returns {key: path} (keys of FILES)."""
    params = params or SceneParams()
    os.makedirs(folder, exist_ok=True)
    paths = {k: os.path.join(folder, v) for k, v in FILES.items()}
    wkt = to_wkt(params.crs)
    style = params.style()
    layout = make_layout(params.seed, params.length, tuple(params.origin), style=style,
                         depth=params.width or DEPTH)
    x0, y0, x1, y1 = layout.bounds
    mis = misalignment(params, ((x0 + x1) / 2, (y0 + y1) / 2))
    truth = mis.inverse()

    progress.step(0.0)
    _write_markings(paths["markings"], layout.markings, wkt)
    _write_markings(paths["other_paint"], layout.other_paint, wkt)
    render_ortho(layout, paths["ortho"], params.cell, wkt, params.seed, progress.sub(0.02, 0.4))
    drive = simulate_drive(layout, paths["pointcloud"], mis, wkt, params.density, params.seed,
                           progress.sub(0.4, 0.97), drift=params.drift_per_100m)
    points = control_points(layout, mis, params)
    write_gpkg(paths["control_points"], points, wkt)
    write_points_file(paths["points"], points, wkt)
    write_transform_json(paths["truth"], truth, params.crs, source="synthetic scene truth",
                         seed=params.seed, drift_per_100m=list(params.drift_per_100m))
    write_json(paths["scene"], {"params": asdict(params), "files": FILES, "style": asdict(style),
                                "misalignment": mis.to_dict(params.crs,
                                                            decomposition=mis.decompose()),
                                "pointcloud": drive},
               default=_plain)
    progress.set(1.0)
    return paths


def _plain(value):
    """JSON for what json does not know: numpy numbers, tuples of them."""
    return float(value) if np.isscalar(value) else list(value)


def _write_markings(path, markings, wkt):
    fields = [("class_id", int), ("class_name", str), ("wear", float), ("paint", str),
              ("kind", str), ("contrast", float)]
    feats = ((m.geometry, {"class_id": m.class_id,
                           "class_name": BY_ID[m.class_id].name if m.class_id else "other_paint",
                           "wear": m.wear, "paint": m.color, "kind": m.kind,
                           "contrast": m.contrast}) for m in markings)
    write_layer(path, "markings", "Polygon", fields, feats, wkt)


def control_points(layout, mis, params):
    """Well-defined marking corners, spread over the scene, visible in the ortho.

    Both ends carry independent picking noise, as a person clicking them would add.
    """
    rng = np.random.default_rng([params.seed, 2])
    cand = _corner_candidates(layout)
    chosen = _spread(cand, params.n_control, rng)
    noise = params.picking_noise
    points = []
    for i, (x, y) in enumerate(chosen):
        sx, sy = mis.apply(x, y)
        points.append(ControlPoint(
            f"GCP{i + 1:02d}", float(sx + rng.normal(0, noise)), float(sy + rng.normal(0, noise)),
            float(x + rng.normal(0, noise)), float(y + rng.normal(0, noise)), True,
            "check" if i % 3 == 2 else "control", "manual"))
    return points


def _corner_candidates(layout):
    """Sharp convex corners of good-anchor markings that no car or tree hides in the ortho."""
    x0, y0, x1, y1 = layout.bounds
    hidden = [c.footprint().buffer(0.5) for c in layout.ortho_cars]
    hidden += [Point(t.x, t.y).buffer(t.crown_r + 0.3) for t in layout.trees]
    out = []
    for m in layout.markings:
        if not BY_ID[m.class_id].anchor or m.wear > 0.3:
            continue
        for poly in getattr(m.geometry, "geoms", [m.geometry]):
            ring = np.asarray(poly.exterior.coords)[:-1]
            for k in range(len(ring)):
                p, a, b = ring[k], ring[k - 1], ring[(k + 1) % len(ring)]
                u, v = a - p, b - p
                cosang = u @ v / (np.linalg.norm(u) * np.linalg.norm(v) + 1e-12)
                inside = x0 + 1 < p[0] < x1 - 1 and y0 + 1 < p[1] < y1 - 1
                if cosang > -0.3 and inside and not any(h.contains(Point(p)) for h in hidden):
                    out.append(p)
    return np.array(out)


def _spread(cand, n, rng):
    """Farthest-point sampling: n candidates that cover the scene evenly."""
    if len(cand) <= n:
        return cand
    picked = [int(rng.integers(len(cand)))]
    dist = np.linalg.norm(cand - cand[picked[0]], axis=1)
    for _ in range(n - 1):
        picked.append(int(np.argmax(dist)))
        dist = np.minimum(dist, np.linalg.norm(cand - cand[picked[-1]], axis=1))
    return cand[picked]
