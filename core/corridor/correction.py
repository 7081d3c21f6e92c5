"""The corridor correction (DESIGN.md contract): affine knots along the drive, linear between.

A knot carries the seven-key transform's a–f at a value of the parameter (`gps_time`, or
`distance` along a path line). Between two knots each of a–f is interpolated linearly, so the
correction at a point is the same blend of the two knots' mapped positions: continuous at every
knot, and exactly the knot's affine at it. Before the first knot and after the last the end
knots hold (constant extrapolation).
"""
import json

import numpy as np

from ..atomic import write_json
from ..errors import InputError
from ..transform import DIRECTION, read_json

PARAMETERS = ("gps_time", "distance")
KEYS = ("a", "b", "c", "d", "e", "f")
CONTRACT = ("type", "crs", "direction", "parameter", "interpolation", "extrapolation", "knots",
            "path", "track")


class Corridor:
    """Knots (parameter values `at`, an (n, 6) array of a–f) and how to evaluate them."""

    def __init__(self, at, coefs, crs, parameter="gps_time", path=None, knots=None, extra=None,
                 track=None):
        order = np.argsort(at, kind="stable")
        self.at = np.asarray(at, float)[order]
        self.coefs = np.asarray(coefs, float).reshape(-1, 6)[order]
        self.crs, self.parameter, self.path = crs, parameter, path
        self.knots = [knots[i] for i in order] if knots else [{} for _ in order]
        self.extra = extra or {}
        self.track = None if track is None else np.asarray(track, float).reshape(-1, 3)

    def coefficients(self, t):
        """a–f at each parameter value of `t`: an (n, 6) array."""
        t = np.asarray(t, float)
        if len(self.at) == 1:
            return np.repeat(self.coefs, t.size, axis=0)
        tc = np.clip(t, self.at[0], self.at[-1])
        i = np.clip(np.searchsorted(self.at, tc, side="right") - 1, 0, len(self.at) - 2)
        w = ((tc - self.at[i]) / (self.at[i + 1] - self.at[i]))[:, None]
        return (1.0 - w) * self.coefs[i] + w * self.coefs[i + 1]

    def apply(self, x, y, t):
        """Corrected (X, Y) of points (x, y) at parameter values t."""
        x, y = np.asarray(x, float), np.asarray(y, float)
        k = self.coefficients(t)
        return k[:, 0] * x + k[:, 1] * y + k[:, 4], k[:, 2] * x + k[:, 3] * y + k[:, 5]

    def parameter_of(self, x, y, gps_time):
        """The parameter of points: their GPS time, or their distance along the path line."""
        if self.parameter == "gps_time":
            return np.asarray(gps_time, float)
        return distance_along(self.path, x, y)

    def parameter_at(self, x, y):
        """(parameter, distance to the track) of places (x, y): those of the nearest point of
        the track polyline, the parameter linear along each of its pieces. Where the drive
        passes a place twice, the nearer pass wins."""
        if self.track is None or len(self.track) < 2:
            raise InputError("this corridor correction has no track (the drive's path), so it "
                             "cannot say which part of the drive a place belongs to; run "
                             "semreg:registercorridor again to write one")
        return track_parameter(self.track, x, y)

    def to_dict(self):
        knots = [{"at": float(t), **dict(zip(KEYS, map(float, c))), **meta}
                 for t, c, meta in zip(self.at, self.coefs, self.knots)]
        doc = {"type": "corridor", "crs": self.crs, "direction": DIRECTION,
               "parameter": self.parameter, "interpolation": "linear",
               "extrapolation": "constant", "knots": knots}
        if self.path is not None:
            doc["path"] = [list(map(float, p)) for p in self.path]
        if self.track is not None:
            doc["track"] = self.track.tolist()
        return {**doc, **self.extra}


def track_parameter(track, x, y):
    """(parameter, distance to the track) of places (x, y) along a track [[parameter, x, y],
    ...]: those of the nearest point of its polyline, the parameter linear along each piece."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    best_d2, best_t = np.full(x.shape, np.inf), np.zeros(x.shape)
    for (t0, x0, y0), (t1, x1, y1) in zip(track[:-1], track[1:]):
        ux, uy = x1 - x0, y1 - y0
        length2 = ux * ux + uy * uy
        u = np.zeros(x.shape) if length2 == 0 else \
            np.clip(((x - x0) * ux + (y - y0) * uy) / length2, 0.0, 1.0)
        d2 = (x - x0 - u * ux) ** 2 + (y - y0 - u * uy) ** 2
        nearer = d2 < best_d2
        best_d2[nearer], best_t[nearer] = d2[nearer], (t0 + u * (t1 - t0))[nearer]
    return best_t, np.sqrt(best_d2)


def track_points(track, at):
    """(n, 2) places of the track [[parameter, x, y], ...] at parameter values `at`, linear
    between its points."""
    return np.column_stack([np.interp(at, track[:, 0], track[:, k]) for k in (1, 2)])


def distance_along(path, x, y):
    """Distance of points projected on the line path[0] → path[1], from path[0]."""
    (x0, y0), (x1, y1) = path
    ux, uy = x1 - x0, y1 - y0
    norm = np.hypot(ux, uy)
    return ((np.asarray(x, float) - x0) * ux + (np.asarray(y, float) - y0) * uy) / norm


def write_corridor_json(path, corridor):
    write_json(path, corridor.to_dict())


def is_corridor_json(path):
    """Whether a JSON file holds a corridor correction (False for anything else)."""
    try:
        with open(path, encoding="utf-8") as fh:
            return json.load(fh).get("type") == "corridor"
    except (OSError, ValueError, AttributeError):
        return False


def read_corridor_json(path):
    """A Corridor from its JSON; a clear error for what is not one."""
    doc = read_json(path, "corridor file")
    problem = _problem(doc)
    if problem:
        raise InputError(f"corridor file {path} {problem}; write it with "
                         "semreg:registercorridor")
    at = [k["at"] for k in doc["knots"]]
    coefs = [[k[c] for c in KEYS] for k in doc["knots"]]
    meta = [{k: v for k, v in knot.items() if k != "at" and k not in KEYS}
            for knot in doc["knots"]]
    extra = {k: v for k, v in doc.items() if k not in CONTRACT}
    return Corridor(at, coefs, doc["crs"], doc["parameter"], doc.get("path"), meta, extra,
                    doc.get("track"))


def _problem(doc):
    if not isinstance(doc, dict) or doc.get("type") != "corridor":
        return "is not a corridor correction (type must be 'corridor')"
    if doc.get("direction") != DIRECTION:
        return f"has direction {doc.get('direction')!r}, expected {DIRECTION!r}"
    if doc.get("parameter") not in PARAMETERS:
        return f"varies along {doc.get('parameter')!r}; expected one of {PARAMETERS}"
    if doc["parameter"] == "distance" and len(doc.get("path") or []) != 2:
        return "varies along distance but has no path line (two points)"
    knots = doc.get("knots") or []
    if not knots or any(k not in knot for knot in knots for k in ("at", *KEYS)):
        return "has no knots, or a knot without 'at' and a–f"
    return ""
