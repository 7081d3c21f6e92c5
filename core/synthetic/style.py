"""What a scene looks like beyond its seed's layout draws: the marking standard, the layout kind,
the surface, the occluders and both sensors' character.

`Style()` is the demo's one style (Taiwanese markings on a four-way junction, today's sensors):
with it the generator draws exactly the scenes it always drew. `draw_style(seed)` draws every
field from the ranges real roads and sensors span (core/standards.py for the markings), from a
random stream of its own, so the same seed gives the same style.
"""
from dataclasses import dataclass, field, replace

import numpy as np

from .. import standards
from ..errors import InputError
from .shapes import ArrowSpec

LAYOUTS = ("four_way", "t_junction", "straight", "curve", "roundabout", "parking_lot",
           "highway", "narrow")
SPEEDS = ("20", "30", "40", "50", "60", "70", "80", "90", "100", "110")


@dataclass(frozen=True)
class MarkingStyle:
    family: str = "taiwan"          # taiwan (the demo), east_asian, european, north_american
    lanes: int = 2                  # lanes per direction
    lane_w: float = 3.5
    line_w: float = 0.12            # dashed lane lines
    edge_w: float = 0.15
    dash: float = 4.0
    gap: float = 6.0
    centre: str = "double_solid"    # double_solid, single_solid, dashed
    centre_colour: str = "yellow"
    centre_w: float = 0.12
    centre_gap: float = 0.18        # between the two lines of a double centre line
    kerb_line: str = "red"          # no-parking kerb line colour, or "" for none
    stop_w: float = 0.4
    crossing: str = "zebra"         # zebra, continental, ladder, dotted
    stripe_w: float = 0.4
    stripe_gap: float = 0.4
    crossing_len: float = 3.0
    bike_crossing: bool = True
    bike_square: float = 0.4
    waiting_zone: bool = True
    arrow: ArrowSpec = ArrowSpec()
    speed: str = "50"
    text_h: float = 2.5
    text_stroke: float = 0.15
    give_way: str = "teeth"         # teeth or broken, where a minor road meets a major one
    wear_max: float = 0.45          # wear of each marking is drawn in [0, wear_max]
    contrast_min: float = 1.0       # paint contrast of each marking in [contrast_min, 1]
    missing: float = 0.0            # share of markings with a piece worn away
    ghosts: int = 0                 # old markings left faintly visible (unclassed paint)


@dataclass(frozen=True)
class SurfaceStyle:
    material: str = "asphalt"       # asphalt or concrete (slabs with joints)
    m2_per_patch: float = 120.0     # carriageway area per asphalt repair
    m2_per_crack: float = 60.0
    manholes: int = 0
    wet: int = 0                    # wet patches: darker in the ortho, far darker in LiDAR
    tar_seams: int = 0


@dataclass(frozen=True)
class OccluderStyle:
    car_every: float = 12.0         # metres of road per moving car
    trucks: float = 0.0             # share of vehicles that are trucks or buses
    pedestrians: int = 0
    tree_gap: tuple = (7.0, 11.0)   # metres between trees along a sidewalk
    crown_r: tuple = (2.0, 3.2)
    building_h: tuple = (6.0, 15.0)


@dataclass(frozen=True)
class OrthoStyle:
    blur_px: float = 0.55           # optical blur sigma, pixels
    gain: float = 1.0               # exposure
    white_balance: tuple = (1.0, 1.0, 1.0)
    jpeg_quality: int = 0           # 0: no JPEG round trip
    sun_azimuth: float = 155.0      # degrees from north, clockwise
    sun_elevation: float = 50.0


@dataclass(frozen=True)
class LidarStyle:
    falloff_range: float = 30.0     # range at which an echo has lost half its strength
    incidence_power: float = 1.0    # echo ∝ cos(incidence) ** power
    striping: float = 0.0           # sigma of a per-scan-line gain (calibration striping)
    head_gains: tuple = (1.0, 1.0)  # the two heads (or passes) disagree on gain
    intensity_bits: int = 16        # 8, 12 or 16: the sensor's intensity scale
    passes: int = 1                 # 2: a second drive back along the other side


@dataclass(frozen=True)
class Style:
    layout: str = "four_way"
    markings: MarkingStyle = MarkingStyle()
    surface: SurfaceStyle = SurfaceStyle()
    occluders: OccluderStyle = OccluderStyle()
    ortho: OrthoStyle = OrthoStyle()
    lidar: LidarStyle = LidarStyle()
    extras: dict = field(default_factory=dict, compare=False)


def check_layout(name):
    if name not in LAYOUTS:
        raise InputError(f"unknown layout {name!r}; known: {', '.join(LAYOUTS)} or 'random'")
    return name


def draw_style(seed, layout="random"):
    """A style drawn from the ranges of real roads and sensors; `layout` a name or 'random'."""
    # one stream per concern: choosing a layout by name changes nothing else
    streams = [np.random.default_rng([seed, 1313, k]) for k in range(6)]
    rng = streams[0]
    drawn = LAYOUTS[rng.integers(len(LAYOUTS))]
    kind = check_layout(drawn if layout in (None, "random") else layout)
    family = list(standards.FAMILIES)[rng.integers(len(standards.FAMILIES))]
    marks = _markings(streams[1], family, kind)
    return Style(layout=kind, markings=marks, surface=_surface(streams[2]),
                 occluders=_occluders(streams[3]), ortho=_ortho(streams[4]),
                 lidar=_lidar(streams[5]))


def _pick(rng, options):
    return options[rng.integers(len(options))]


def _markings(rng, family, kind):
    std, choice = standards.FAMILIES[family], standards.FAMILY_CHOICES[family]
    common = standards.COMMON
    draw = {name: r.draw(rng) for name, r in std.items()}
    # six-lane roads are rarer than two- and four-lane ones (and fill a 40 m scene)
    lanes = {"highway": 3, "narrow": 1, "parking_lot": 1}.get(
        kind, int(rng.choice([1, 2, 3], p=[0.35, 0.5, 0.15])))
    lane_w = draw["lane_width"] if kind != "narrow" else float(rng.uniform(2.75, 3.1))
    dash, gap = draw["dash_length"], draw["dash_gap"]
    if kind == "highway":
        dash, gap = common["highway_dash_length"].draw(rng), common["highway_dash_gap"].draw(rng)
    arrow_len = draw["arrow_length"] if kind != "parking_lot" else common["arrow_length"].draw(rng)
    scale = min(1.0, arrow_len / 4.0)    # short arrows have narrower heads
    arrow = ArrowSpec(length=arrow_len, shaft_w=draw["arrow_shaft_width"],
                      head_w=draw["arrow_head_width"] * scale,
                      head_l=min(draw["arrow_head_length"], 0.4 * arrow_len),
                      head=_pick(rng, choice["arrow_head"]),
                      turn_deg=common["turn_angle_deg"].draw(rng))
    centre_colour = _pick(rng, choice["centre_colour"])
    return MarkingStyle(
        family=family, lanes=lanes, lane_w=lane_w, line_w=draw["line_width"],
        edge_w=min(0.3, draw["line_width"] * rng.uniform(1.0, 1.6)), dash=dash, gap=gap,
        centre=_pick(rng, standards.CHOICES["centre_line"]), centre_colour=centre_colour,
        centre_w=draw["line_width"], centre_gap=draw["double_line_gap"],
        kerb_line=_pick(rng, ("", "yellow", "red") if family == "east_asian" else ("", "yellow")),
        stop_w=draw["stop_width"], crossing=_pick(rng, choice["crossing"]),
        stripe_w=draw["crossing_stripe_width"], stripe_gap=draw["crossing_stripe_gap"],
        crossing_len=draw["crossing_length"], bike_crossing=bool(rng.random() < 0.5),
        bike_square=draw["bike_square"], waiting_zone=choice["waiting_zone"] and rng.random() < 0.5,
        arrow=arrow, speed=_pick(rng, SPEEDS), text_h=draw["text_height"],
        text_stroke=draw["text_stroke"], give_way=_pick(rng, ("teeth", "broken")),
        wear_max=float(rng.uniform(0.2, 0.8)),
        contrast_min=common["paint_contrast"].lo + float(rng.uniform(0, 0.6)),
        missing=float(rng.uniform(0.0, 0.3)), ghosts=int(rng.integers(0, 4)))


def _surface(rng):
    return SurfaceStyle(material="concrete" if rng.random() < 0.2 else "asphalt",
                        m2_per_patch=float(rng.uniform(60.0, 600.0)),
                        m2_per_crack=float(rng.uniform(30.0, 300.0)),
                        manholes=int(rng.integers(0, 5)), wet=int(rng.integers(0, 3)),
                        tar_seams=int(rng.integers(0, 6)))


def _occluders(rng):
    lo = float(rng.uniform(5.0, 11.0))
    h = float(rng.uniform(4.0, 12.0))
    return OccluderStyle(car_every=float(rng.uniform(6.0, 25.0)), trucks=float(rng.uniform(0, 0.3)),
                         pedestrians=int(rng.integers(0, 12)), tree_gap=(lo, lo + 4.0),
                         crown_r=(float(rng.uniform(1.5, 2.5)), float(rng.uniform(2.6, 4.5))),
                         building_h=(h, h + float(rng.uniform(3.0, 18.0))))


def _ortho(rng):
    return OrthoStyle(blur_px=float(rng.uniform(0.4, 1.4)), gain=float(rng.uniform(0.8, 1.2)),
                      white_balance=tuple(float(v) for v in rng.uniform(0.92, 1.08, 3)),
                      jpeg_quality=int(_pick(rng, (0, 60, 75, 90))),
                      sun_azimuth=float(rng.uniform(0.0, 360.0)),
                      sun_elevation=float(rng.uniform(25.0, 75.0)))


def _lidar(rng):
    g = float(rng.uniform(0.75, 1.0))
    gains = (1.0, g) if rng.random() < 0.5 else (g, 1.0)
    return LidarStyle(falloff_range=float(rng.uniform(15.0, 45.0)),
                      incidence_power=float(rng.uniform(0.5, 1.5)),
                      striping=float(rng.uniform(0.0, 0.06)), head_gains=gains,
                      intensity_bits=int(_pick(rng, (8, 12, 16))),
                      passes=int(_pick(rng, (1, 1, 2))))


def with_layout(style, layout):
    """The same style on another layout."""
    return replace(style, layout=check_layout(layout))
