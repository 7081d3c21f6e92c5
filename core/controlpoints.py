"""Control points: the DESIGN.md layer schema and the QGIS Georeferencer `.points` format.

A control point pairs a point-cloud position (src_x, src_y) with the same feature on the
reference ortho (dst_x, dst_y). `role` says whether it may be fitted (`control`) or only checks
the result (`check`); `origin` whether a person measured it (`manual`) or a match made it
(`auto`).
"""
from dataclasses import asdict, dataclass

from shapely.geometry import Point

from .atomic import atomic_path
from .errors import InputError
from .vector_io import read_layer, write_layer

LAYER = "control_points"
FIELDS = [("gcp_id", str), ("src_x", float), ("src_y", float), ("dst_x", float),
          ("dst_y", float), ("enabled", bool), ("role", str), ("origin", str)]
POINTS_HEADER = "mapX,mapY,sourceX,sourceY,enable,dX,dY,residual"
ROLES = ("control", "check")
ORIGINS = ("manual", "auto")


@dataclass
class ControlPoint:
    gcp_id: str
    src_x: float
    src_y: float
    dst_x: float
    dst_y: float
    enabled: bool = True
    role: str = "control"
    origin: str = "manual"


def write_gpkg(path, points, crs_wkt=""):
    """Write control points as a GeoPackage point layer (geometry at dst_x, dst_y)."""
    write_layer(path, LAYER, "Point", FIELDS,
                ((Point(p.dst_x, p.dst_y), asdict(p)) for p in points), crs_wkt)


def read_gpkg(path):
    """Read a control-point layer; checks the schema and the role/origin values."""
    rows, crs = read_layer(path)
    points = []
    for i, (_, attrs) in enumerate(rows, 1):
        missing = [name for name, _ in FIELDS if name not in attrs]
        if missing:
            raise InputError(f"control-point layer {path} lacks the fields {', '.join(missing)}")
        p = ControlPoint(str(attrs["gcp_id"]), *(float(attrs[k]) for k in
                                                 ("src_x", "src_y", "dst_x", "dst_y")),
                         bool(attrs["enabled"]), attrs["role"] or "control",
                         attrs["origin"] or "manual")
        if p.role not in ROLES or p.origin not in ORIGINS:
            raise InputError(f"control point {p.gcp_id} in {path} (feature {i}) has role "
                             f"{p.role!r}/origin {p.origin!r}; use {ROLES} and {ORIGINS}")
        points.append(p)
    return points, crs


def write_points_file(path, points, crs_wkt="", residuals=None):
    """Write a QGIS Georeferencer `.points` file (map = reference, source = point cloud).

    residuals: optional {gcp_id: (dx, dy)} written in the dX, dY, residual columns.
    """
    lines = []
    if crs_wkt:
        lines.append("#CRS: " + " ".join(crs_wkt.split()))
    lines.append(POINTS_HEADER)
    for p in points:
        dx, dy = (residuals or {}).get(p.gcp_id, (0.0, 0.0))
        lines.append(",".join([repr(p.dst_x), repr(p.dst_y), repr(p.src_x), repr(p.src_y),
                               "1" if p.enabled else "0", repr(dx), repr(dy),
                               repr((dx * dx + dy * dy) ** 0.5)]))
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write("\n".join(lines) + "\n")


def read_points_file(path, role="control", origin="manual"):
    """Read a `.points` file as QGIS does: optional #CRS line, then a header line that is skipped.

    Returns (points, crs wkt). Ids are P1, P2, … in file order (the format has none).
    """
    try:
        with open(path, encoding="utf-8") as fh:
            lines = [ln.strip() for ln in fh if ln.strip()]
    except FileNotFoundError:
        raise InputError(f"points file {path} does not exist") from None
    crs = ""
    if lines and lines[0].startswith("#CRS:"):
        crs = lines.pop(0)[len("#CRS:"):].strip()
    points = []
    for n, line in enumerate(lines[1:], 2):
        cells = line.split(",") if "," in line else line.split("\t")
        if len(cells) < 4:
            raise InputError(f"points file {path}: malformed line {n}: {line!r}")
        try:
            x, y, sx, sy = (float(c) for c in cells[:4])
        except ValueError:
            raise InputError(f"points file {path}: line {n} has a non-number: {line!r}") from None
        enabled = cells[4].strip() != "0" if len(cells) > 4 else True
        points.append(ControlPoint(f"P{len(points) + 1}", sx, sy, x, y, enabled, role, origin))
    return points, crs
