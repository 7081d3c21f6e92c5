"""The six-parameter affine and its JSON contract (DESIGN.md).

X = a·x + b·y + e,  Y = c·x + d·y + f   (x, y: point cloud; X, Y: reference ortho), in
absolute coordinates of `crs`. Map coordinates run into the millions, so anything that fits or
composes transforms works around a local origin and converts back here.
"""
import json
import math
from dataclasses import dataclass

import numpy as np

from .atomic import write_json
from .errors import InputError

REQUIRED_KEYS = ("type", "a", "b", "c", "d", "e", "f", "crs", "direction")
DIRECTION = "pointcloud_to_reference"


@dataclass(frozen=True)
class Affine:
    a: float = 1.0
    b: float = 0.0
    c: float = 0.0
    d: float = 1.0
    e: float = 0.0
    f: float = 0.0

    @classmethod
    def from_matrix(cls, m):
        """From a 2×3 (or 3×3) matrix [[a, b, e], [c, d, f]]."""
        m = np.asarray(m, dtype=float)
        return cls(m[0, 0], m[0, 1], m[1, 0], m[1, 1], m[0, 2], m[1, 2])

    @classmethod
    def similarity(cls, scale=1.0, rotation_deg=0.0, tx=0.0, ty=0.0, about=(0.0, 0.0)):
        """Scale and rotate about a point `about`, then shift by (tx, ty)."""
        r = math.radians(rotation_deg)
        ca, sa = scale * math.cos(r), scale * math.sin(r)
        ox, oy = about
        return cls(ca, -sa, sa, ca, ox - ca * ox + sa * oy + tx, oy - sa * ox - ca * oy + ty)

    @property
    def matrix(self):
        return np.array([[self.a, self.b, self.e], [self.c, self.d, self.f], [0.0, 0.0, 1.0]])

    def apply(self, x, y):
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        return self.a * x + self.b * y + self.e, self.c * x + self.d * y + self.f

    def inverse(self):
        return Affine.from_matrix(np.linalg.inv(self.matrix))

    def compose(self, first):
        """The transform that applies `first`, then self."""
        return Affine.from_matrix(self.matrix @ first.matrix)

    def decompose(self):
        """Scales, rotation and shear (degrees) of the linear part: A = R(θ)·[[sx, k], [0, sy]]."""
        a, b, c, d = self.a, self.b, self.c, self.d
        sx = math.hypot(a, c)
        theta = math.atan2(c, a)
        det = a * d - b * c
        shear = (a * b + c * d) / det
        sy = det / sx
        return {"scale_x": sx, "scale_y": sy, "rotation_deg": math.degrees(theta),
                "shear": shear, "translation": [self.e, self.f]}

    def to_dict(self, crs, **extra):
        doc = {"type": "affine", "a": self.a, "b": self.b, "c": self.c, "d": self.d,
               "e": self.e, "f": self.f, "crs": crs, "direction": DIRECTION}
        doc.update(extra)
        return doc


def write_transform_json(path, affine, crs, **extra):
    """Write the transform JSON atomically; extra keys go alongside the seven of the contract."""
    doc = affine.to_dict(crs, decomposition=affine.decompose(), **extra)
    write_json(path, doc)
    return doc


def read_json(path, what):
    """The JSON document in `path`; InputError naming `what` when it is missing or no JSON."""
    try:
        with open(path, encoding="utf-8") as fh:
            return json.load(fh)
    except FileNotFoundError:
        raise InputError(f"{what} {path} does not exist") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"{what} {path} is not valid JSON ({exc})") from None


def read_transform_json(path):
    """Read a transform JSON; returns (Affine, crs, the whole document)."""
    doc = read_json(path, "transform file")
    missing = [k for k in REQUIRED_KEYS if k not in doc]
    if missing:
        raise InputError(f"transform file {path} lacks the keys {', '.join(missing)}; "
                         "write it with semreg:estimatetransform or add them")
    if doc["type"] != "affine" or doc["direction"] != DIRECTION:
        raise InputError(f"transform file {path} is type {doc['type']!r}, direction "
                         f"{doc['direction']!r}; expected 'affine', {DIRECTION!r}")
    return Affine(*(float(doc[k]) for k in "abcdef")), doc["crs"], doc
