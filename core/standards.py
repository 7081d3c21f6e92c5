"""Road-marking dimensions that real national standards span: one table, in metres.

The synthetic generator draws every marking size from these ranges, and the segmentation reads
its size limits from the same table, so neither follows one country's numbers. `FAMILIES` holds
one dict of named ranges per standard family (what a country group paints); `ENVELOPE` is the
union over the families, the range a detector has to hold over. Values come from the published
standards, rounded: Taiwan, Japan, Korea and China (east_asian), the Vienna-convention countries
with Germany, France and the UK (european), the MUTCD for the USA and Canada (north_american).

Names: `*_width` across the paint, `*_length` along the direction of travel, `*_gap` between two
pieces of one marking. Categorical choices (arrow heads, crossing kinds, paint colours) are in
`CHOICES`. Plain Python: no numpy, no qgis.
"""
from dataclasses import dataclass


@dataclass(frozen=True)
class Range:
    lo: float
    hi: float

    def __contains__(self, value):
        return self.lo <= value <= self.hi

    def draw(self, rng):
        """A value uniformly in the range, from a numpy Generator."""
        return float(rng.uniform(self.lo, self.hi))


R = Range

FAMILIES = {
    "east_asian": {
        "lane_width": R(3.0, 3.5),
        "line_width": R(0.10, 0.15),       # lane and edge lines
        "dash_length": R(2.0, 6.0),
        "dash_gap": R(2.0, 9.0),
        "double_line_gap": R(0.10, 0.20),  # between the two lines of a double centre line
        "stop_width": R(0.30, 0.60),
        "arrow_length": R(3.0, 6.0),
        "arrow_shaft_width": R(0.15, 0.30),
        "arrow_head_width": R(0.60, 0.90),
        "arrow_head_length": R(1.0, 2.0),
        "crossing_stripe_width": R(0.40, 0.45),
        "crossing_stripe_gap": R(0.40, 0.60),
        "crossing_length": R(3.0, 6.0),    # how deep a crossing is along the road
        "bike_square": R(0.40, 0.50),
        "text_height": R(2.5, 5.0),
        "text_stroke": R(0.12, 0.25),
    },
    "european": {
        "lane_width": R(3.0, 3.75),
        "line_width": R(0.10, 0.30),
        "dash_length": R(1.0, 6.0),
        "dash_gap": R(2.0, 12.0),
        "double_line_gap": R(0.10, 0.30),
        "stop_width": R(0.20, 0.50),
        "arrow_length": R(4.0, 7.5),
        "arrow_shaft_width": R(0.10, 0.25),
        "arrow_head_width": R(0.50, 0.90),
        "arrow_head_length": R(1.5, 2.5),
        "crossing_stripe_width": R(0.40, 0.60),
        "crossing_stripe_gap": R(0.40, 0.60),
        "crossing_length": R(2.5, 5.0),
        "bike_square": R(0.40, 0.50),
        "text_height": R(1.6, 3.0),
        "text_stroke": R(0.10, 0.20),
    },
    "north_american": {
        "lane_width": R(3.0, 3.65),
        "line_width": R(0.10, 0.20),
        "dash_length": R(3.0, 4.6),
        "dash_gap": R(6.0, 12.0),
        "double_line_gap": R(0.10, 0.25),
        "stop_width": R(0.30, 0.60),
        "arrow_length": R(2.4, 7.3),
        "arrow_shaft_width": R(0.15, 0.25),
        "arrow_head_width": R(0.90, 1.20),
        "arrow_head_length": R(0.9, 1.5),
        "crossing_stripe_width": R(0.30, 0.60),
        "crossing_stripe_gap": R(0.30, 0.60),
        "crossing_length": R(1.8, 4.0),
        "bike_square": R(0.40, 0.50),
        "text_height": R(2.4, 3.0),
        "text_stroke": R(0.10, 0.20),
    },
}

# Marking-wide ranges that do not depend on the family.
COMMON = {
    # small arrows on parking aisles and bicycle lanes: widens the families' arrow_length
    "arrow_length": R(1.5, 3.0),
    "highway_dash_length": R(4.0, 6.0),
    "highway_dash_gap": R(9.0, 12.0),
    "turn_angle_deg": R(30.0, 90.0),        # a turn branch off the shaft
    "give_way_tooth_base": R(0.30, 0.60),   # shark teeth and give-way triangles
    "give_way_tooth_height": R(0.45, 0.90),
    "hatch_width": R(0.20, 0.50),           # stripes of a hatched (chevron) area
    "hatch_gap": R(0.80, 3.0),
    "stall_width": R(2.3, 2.8),             # parking bays
    "stall_length": R(4.5, 5.5),
    "stall_line_width": R(0.10, 0.15),
    "paint_contrast": R(0.2, 1.0),          # paint left, as a fraction of fresh paint's contrast
}

CHOICES = {
    "arrow_head": ("triangle", "barbed", "slender"),   # east_asian, european, north_american …
    "crossing": ("zebra", "continental", "ladder", "dotted"),
    "centre_line": ("double_solid", "single_solid", "dashed"),
    "paint": ("white", "yellow", "red"),
}

# What each family usually paints, for the generator's draws (a standard does not use them all).
FAMILY_CHOICES = {
    "east_asian": {"arrow_head": ("triangle", "slender"), "crossing": ("zebra", "continental"),
                   "centre_colour": ("yellow",), "waiting_zone": True},
    "european": {"arrow_head": ("barbed", "slender"), "crossing": ("zebra", "dotted"),
                 "centre_colour": ("white",), "waiting_zone": False},
    "north_american": {"arrow_head": ("triangle",), "crossing": ("continental", "ladder"),
                       "centre_colour": ("yellow",), "waiting_zone": False},
}


def envelope(name):
    """The range of `name` over every family (and COMMON): what a detector must hold over."""
    ranges = [f[name] for f in FAMILIES.values() if name in f]
    if name in COMMON:
        ranges.append(COMMON[name])
    if not ranges:
        raise KeyError(f"no standard range named {name!r}")
    return Range(min(r.lo for r in ranges), max(r.hi for r in ranges))


ENVELOPE = {name: envelope(name) for name in {*FAMILIES["east_asian"], *COMMON}}

# Marking kinds that have no class of their own among the 13: painted in both sensors (they are
# paint a registration can use) but kept out of the truth classes, in `other_paint`.
UNCLASSED = ("give_way", "hatched_area", "parking_stall", "bicycle_symbol", "ghost")

# Drawn kinds that map onto one of the 13 classes (core/classes.py), nearest by shape and role.
CLASS_OF = {
    "turn_left_arrow": "straight_left_arrow",     # one head bending left: the left class
    "turn_right_arrow": "straight_right_arrow",
    "merge_arrow": "straight_arrow",              # one head, pointing ahead at a slant
    "zebra": "pedestrian_crossing", "continental": "pedestrian_crossing",
    "ladder": "pedestrian_crossing", "dotted": "pedestrian_crossing",
    "centre_double_solid": "directional_restriction_line",
    "centre_single_solid": "directional_restriction_line",
    "centre_dashed": "dashed_lane",
    "bicycle_lane_line": "edge_line",
}
