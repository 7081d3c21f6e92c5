"""The match table shared by matching, filtering and estimation, and its GeoPackage layer.

A match goes from a target (point-cloud raster) point to a reference (ortho) point, both in
map coordinates of the reference CRS. After filtering each match has a status and a reason.
"""
from dataclasses import dataclass, field

import numpy as np
from shapely import wkb
from shapely.geometry import LineString

from .errors import InputError
from .vector_io import read_layer, write_layer

LAYER = "matches"
FIELDS = [("src_x", float), ("src_y", float), ("dst_x", float), ("dst_y", float),
          ("score", float), ("src_class", int), ("dst_class", int), ("method", str),
          ("status", str), ("reason", str), ("residual", float)]


@dataclass
class Matches:
    src: np.ndarray                      # (n, 2) point-cloud side, map units
    dst: np.ndarray                      # (n, 2) ortho side, map units
    score: np.ndarray                    # (n,)
    src_class: np.ndarray                # (n,) class id at the source end (0 = background)
    dst_class: np.ndarray                # (n,)
    method: list                         # (n,) str
    status: list = field(default=None)   # "kept" / "rejected", after filtering
    reason: list = field(default=None)   # "", "semantic", "poor_class", "prior", "ransac"
    residual: np.ndarray = field(default=None)

    def __len__(self):
        return len(self.src)

    def subset(self, mask):
        idx = np.flatnonzero(mask)
        pick = lambda v: None if v is None else [v[i] for i in idx]  # noqa: E731
        return Matches(self.src[idx], self.dst[idx], self.score[idx], self.src_class[idx],
                       self.dst_class[idx], pick(self.method), pick(self.status),
                       pick(self.reason), None if self.residual is None else self.residual[idx])


def write_matches(path, m, crs_wkt="", layer=LAYER):
    n = len(m)
    status = m.status or [""] * n
    reason = m.reason or [""] * n
    resid = m.residual if m.residual is not None else np.full(n, np.nan)
    feats = ((LineString([m.src[i], m.dst[i]]),
              {"src_x": float(m.src[i, 0]), "src_y": float(m.src[i, 1]),
               "dst_x": float(m.dst[i, 0]), "dst_y": float(m.dst[i, 1]),
               "score": float(m.score[i]), "src_class": int(m.src_class[i]),
               "dst_class": int(m.dst_class[i]), "method": m.method[i], "status": status[i],
               "reason": reason[i], "residual": float(resid[i])}) for i in range(n))
    write_layer(path, layer, "LineString", FIELDS, feats, crs_wkt)


def read_matches(path, layer=None):
    """Read a match layer; coordinates from the fields, or from the line ends if absent."""
    rows, crs = read_layer(path, layer)
    src, dst, score, sc, dc, method = [], [], [], [], [], []
    for geom, a in rows:
        if a.get("src_x") is not None:
            s, d = (a["src_x"], a["src_y"]), (a["dst_x"], a["dst_y"])
        elif geom is not None:
            coords = wkb.loads(geom).coords
            s, d = coords[0], coords[-1]
        else:
            raise InputError(f"match layer {path} has a feature without coordinates")
        src.append(s)
        dst.append(d)
        score.append(a.get("score") or 0.0)
        sc.append(a.get("src_class") or 0)
        dc.append(a.get("dst_class") or 0)
        method.append(a.get("method") or "")
    arr = lambda v: np.asarray(v, dtype=float).reshape(-1, 2)  # noqa: E731
    return Matches(arr(src), arr(dst), np.asarray(score, float), np.asarray(sc, int),
                   np.asarray(dc, int), method), crs
