"""What stands on and beside the road: cars (parked and moving), trucks, pedestrians, walls,
trees and poles. Cars and pedestrians differ between the flight and the drive, as they do."""
import math

import numpy as np
from shapely.geometry import Point

from .model import SIDEWALK_W, Box, Pole, Tree
from .roads import free_stretches

CAR_COLOURS = [(200, 200, 205), (30, 30, 35), (150, 20, 25), (40, 60, 120), (220, 220, 220),
               (90, 90, 95)]


def _car(rng, x, y, heading):
    color = tuple(int(c) for c in rng.choice(CAR_COLOURS))
    return Box(x, y, rng.uniform(4.2, 4.9), rng.uniform(1.7, 1.9), rng.uniform(1.4, 1.6),
               heading, "car", color)


def furniture(d):
    """Cars, walls, trees and poles along a corridor layout."""
    lay, rng, oc = d.lay, d.rng, d.style.occluders
    x0, y0, x1, y1 = lay.bounds
    ry, h, lw = lay.road_y, lay.half_road, lay.lane_w
    lane_ys = [ry + (k + 0.5 - lay.lanes) * lw for k in range(2 * lay.lanes)]
    # Cars: some stand in both epochs (parked), most differ between flight and drive.
    n = max(2, int(lay.width / oc.car_every))
    parked = [_car(rng, rng.uniform(x0, x1), ry + side * (h - 1.1), 0.0)
              for side in rng.choice([-1, 1], size=n // 3)] if not lay.stalls else _stalled(d)
    for target in (lay.ortho_cars, lay.lidar_cars):
        target.extend(parked)
        for _ in range(n):
            y = lane_ys[rng.integers(0, len(lane_ys))] + rng.normal(0, 0.2)
            if target is lay.lidar_cars and abs(y - (ry - lw / 2)) < 1.0:
                continue  # the survey vehicle drives in that lane
            car = _car(rng, rng.uniform(x0, x1), y, rng.normal(0, 0.03))
            if not _overlaps(car, target):
                target.append(car)
    for side in (-1, 1):
        wall_y = ry + side * (h + SIDEWALK_W + 0.6)
        for a, b in free_stretches(lay, h + SIDEWALK_W + 0.6):
            lay.walls.append(Box((a + b) / 2, wall_y + side * 2.0, b - a, 4.0,
                                 rng.uniform(*oc.building_h), 0.0, "wall", (160, 150, 140)))
        near_int = lambda x: any(abs(x - cx) < h + SIDEWALK_W + 1  # noqa: E731
                                 for cx in lay.intersections)
        tx = x0 + rng.uniform(2, 6)
        while tx < x1:
            if not near_int(tx):
                ty = ry + side * (h + 1.2)
                lay.trees.append(Tree(tx, ty, 0.15, rng.uniform(*oc.crown_r),
                                      rng.uniform(4.5, 6.0)))
            tx += rng.uniform(*oc.tree_gap)
        px = x0 + rng.uniform(10, 20)
        while px < x1:
            if not near_int(px) and all(abs(px - t.x) > 1.5 for t in lay.trees):
                lay.poles.append(Pole(px, ry + side * (h + 0.5), 0.12, 8.0))
            px += 25.0


def _overlaps(car, others):
    return any(car.footprint().intersects(c.footprint().buffer(0.5)) for c in others)


def _stalled(d):
    """Cars in most parking stalls, nose in."""
    rng = d.extra
    return [_car(rng, x + rng.normal(0, 0.1), y + rng.normal(0, 0.15),
                 math.pi / 2 + rng.normal(0, 0.04))
            for x, y in d.lay.stalls if rng.random() < 0.7]


def extras(d):
    """Trucks among the moving vehicles and pedestrians, for styles that ask for them."""
    oc, rng, lay = d.style.occluders, d.extra, d.lay
    if oc.trucks > 0:
        for cars in (lay.ortho_cars, lay.lidar_cars):
            _trucks(cars, oc.trucks, rng)
    for people in (lay.ortho_people, lay.lidar_people):
        for _ in range(oc.pedestrians):
            p = _walker(lay, rng)
            if p is not None:
                people.append(p)


def _trucks(cars, share, rng):
    """Turn a share of the moving cars into trucks and buses, where they fit."""
    for i, car in enumerate(cars):
        if car.heading == 0.0 or abs(math.sin(car.heading)) > 0.3 or rng.random() >= share:
            continue  # parked cars (heading exactly 0, or in a stall) stay cars
        truck = Box(car.cx, car.cy, float(rng.uniform(7.0, 12.0)), float(rng.uniform(2.4, 2.55)),
                    float(rng.uniform(3.0, 3.8)), car.heading, "truck",
                    tuple(int(c) for c in rng.choice([(230, 230, 225), (60, 110, 60),
                                                      (200, 160, 40)])))
        if not _overlaps(truck, cars[:i] + cars[i + 1:]):
            cars[i] = truck


def _walker(lay, rng):
    """A pedestrian on a sidewalk or on the road's edge (a narrow, tall cylinder)."""
    x0, y0, x1, y1 = lay.bounds
    for _ in range(20):
        x, y = rng.uniform(x0 + 1, x1 - 1), rng.uniform(y0 + 1, y1 - 1)
        near_road = lay.carriageway.distance(Point(x, y)) < 2.5
        if near_road and not any(w.footprint().contains(Point(x, y)) for w in lay.walls):
            return Pole(float(x), float(y), float(rng.uniform(0.2, 0.28)),
                        float(rng.uniform(1.5, 1.9)))
    return None
