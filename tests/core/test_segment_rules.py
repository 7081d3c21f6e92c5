"""Stage 2, classical method: the shape and naming rules on drawn paint masks (2 cm cells),
for the cases occlusions make: stray pixels stuck to an arrow's tail, a blob hanging off a
kerb strip, a line cut into even pieces by what hides it."""
from pathlib import Path

import cv2
import numpy as np

from semantic_registration.core.classes import class_id
from semantic_registration.core.segment.parts import find_parts
from semantic_registration.core.segment.rules import classify
from semantic_registration.core.segment.shapes import BAR_STROKE, arrow_class, kind

CELL = (0.02, 0.02)
DATA = Path(__file__).parent.parent / "data"


def _px(metres):
    return int(round(metres / CELL[0]))


def _parts(mask):
    logb = np.where(mask, np.log(200.0), np.log(50.0)).astype(np.float32)
    return find_parts(mask, logb, np.zeros(mask.shape, np.uint8), CELL, 0.02)


def _arrow(mask, x0, y, length=5.0, shaft=0.3, head=(1.5, 0.9)):
    """A straight arrow pointing east: shaft from x0, head at the far end (metres)."""
    x1 = x0 + length - head[0]
    cv2.rectangle(mask, (_px(x0), _px(y - shaft / 2)), (_px(x1), _px(y + shaft / 2)), 1, -1)
    tri = np.array([(_px(x1), _px(y - head[1] / 2)), (_px(x1), _px(y + head[1] / 2)),
                    (_px(x0 + length), _px(y))], np.int32)
    cv2.fillPoly(mask, [tri], 1)


def test_an_arrow_with_a_car_s_lights_stuck_to_its_tail_keeps_its_head():
    """A car's rim and lamps glued to the tail stretch it across more than the last quarter
    of the head is wide: the head is still told by its paint area per slice, not by the
    extent across."""
    mask = np.zeros((_px(3), _px(7)), np.uint8)
    _arrow(mask, 1.0, 1.5, length=3.6)      # the rest of its shaft under the car
    cv2.line(mask, (_px(1.02), _px(1.2)), (_px(1.02), _px(1.8)), 1, 2)
    for dy in (-0.3, 0.3):
        cv2.circle(mask, (_px(1.04), _px(1.5 + dy)), _px(0.04), 1, -1)
    (part,) = _parts(mask.astype(bool))
    assert kind(part, CELL) == "arrow"
    assert arrow_class(part, CELL) == class_id("straight_arrow")


def test_a_blob_hanging_off_one_side_of_a_kerb_strip_is_no_arrow():
    """A head's barbs reach out on both sides of its shaft; a kerb strip with a blob of
    pavement under one end has its 'barb' on one side only."""
    mask = np.zeros((_px(3), _px(7)), np.uint8)
    cv2.rectangle(mask, (_px(1.0), _px(1.3)), (_px(5.4), _px(1.55)), 1, -1)
    blob = np.array([(_px(3.8), _px(1.55)), (_px(5.4), _px(1.55)), (_px(4.2), _px(2.15))],
                    np.int32)
    cv2.fillPoly(mask, [blob], 1)
    (part,) = _parts(mask.astype(bool))
    assert kind(part, CELL) != "arrow"
    # the same strip with the head drawn on both sides is one
    both = np.zeros_like(mask)
    _arrow(both, 1.0, 1.5, length=4.4, shaft=0.35)
    (arrow,) = _parts(both.astype(bool))
    assert kind(arrow, CELL) == "arrow"


def _even_pieces():
    """Three 4 m pieces of a 0.15 m line on one axis, 4.5 m apart, and the gaps' pixels."""
    mask = np.zeros((_px(2), _px(25)), np.uint8)
    gaps = np.zeros_like(mask, bool)
    for k in range(3):
        x0 = 1.0 + k * 8.5
        cv2.rectangle(mask, (_px(x0), _px(0.93)), (_px(x0 + 4.0), _px(1.07)), 1, -1)
        gaps[:, _px(x0 - 4.5):_px(x0)] = True
    gaps[:, _px(21.0):] = True
    return mask.astype(bool), gaps


def test_even_pieces_are_dashes_on_bare_road_and_a_hidden_line_between_crowns():
    """The same three even pieces: dashes of a lane line when the road past their ends is
    seen bare, an edge line cut by crowns when what lies past their ends is hidden."""
    mask, gaps = _even_pieces()
    parts = _parts(mask)
    assert len(parts) == 3
    dashes = classify(parts, CELL, bare=~mask)
    assert {m.class_id for m in dashes} == {class_id("dashed_lane")}
    hidden = classify(parts, CELL, bare=~mask & ~gaps)
    assert {m.class_id for m in hidden} == {class_id("edge_line")}
    assert len(hidden) == len(dashes) == 3


def test_an_arrow_tied_to_a_kerb_line_by_a_pole_is_not_one_arrow():
    """A paint part the bench met (seed 1's ortho, tests/data/arrow_tied_to_kerb.png): a
    straight+right arrow whose branch is under a crown, tied by a pole's foot and its shadow
    to the kerb line. Its rectangle leans 34° off the shaft and its tail third is mostly kerb
    and pole, no single shaft: not one arrow (the decomposition then splits it)."""
    mask = cv2.imread(str(DATA / "arrow_tied_to_kerb.png"), cv2.IMREAD_GRAYSCALE) > 0
    (part,) = _parts(mask)
    assert kind(part, CELL) != "arrow"


def test_a_straight_arrow_hugging_a_line_is_a_kerb_not_an_arrow():
    """An arrow stands mid-lane: one whose side lies within CLEARANCE of a line running along
    it is a kerb strip with a blob stuck on; the same arrow a metre off the line is kept."""
    names = {}
    for gap in (0.15, 1.0):
        mask = np.zeros((_px(4), _px(12)), np.uint8)
        cv2.rectangle(mask, (_px(0.5), _px(1.0)), (_px(11.5), _px(1.12)), 1, -1)
        _arrow(mask, 3.0, 1.12 + gap + 0.45)
        markings = classify(_parts(mask.astype(bool)), CELL)
        names[gap] = sorted(m.class_id for m in markings)
    assert names[1.0] == [class_id("straight_arrow"), class_id("edge_line")]
    assert names[0.15] == [class_id("edge_line")]


def test_an_arrow_inside_a_crossing_is_a_broken_stripe():
    """Nothing arrow-shaped stands inside a pedestrian crossing: what looks like one there is
    a stripe broken at the edge of the data. Beside the crossing the same shape is kept."""
    names = {}
    for x in (6.0, 13.0):
        mask = np.zeros((_px(7), _px(15)), np.uint8)
        for k in range(5):
            cv2.rectangle(mask, (_px(1.0 + 2.0 * k), _px(1.0)), (_px(1.5 + 2.0 * k), _px(5.0)),
                          1, -1)
        # an arrow pointing south, between two stripes or beside the crossing
        cv2.rectangle(mask, (_px(x - 0.15), _px(0.8)), (_px(x + 0.15), _px(4.3)), 1, -1)
        head = [(_px(x - 0.45), _px(4.3)), (_px(x + 0.45), _px(4.3)), (_px(x), _px(5.8))]
        cv2.fillPoly(mask, [np.array(head, np.int32)], 1)
        names[x] = sorted(m.class_id for m in classify(_parts(mask.astype(bool)), CELL))
    assert names[13.0] == [class_id("straight_arrow"), class_id("pedestrian_crossing")]
    assert names[6.0] == [class_id("pedestrian_crossing")]


def _drawn_arrow(make, spec):
    """The part of arrow `make(spec=spec)` burnt at 2 cm, turned 17° off the grid."""
    from shapely import affinity

    from semantic_registration.core.geom_raster import burn
    from semantic_registration.core.raster_io import Grid

    geom = affinity.translate(affinity.rotate(make(spec=spec), 17.0, origin=(0, 0)), 5, -5)
    mask = burn(Grid(0.0, 0.0, CELL[0], CELL[1], 500, 500), [(geom, 1)]) > 0
    return max(_parts(mask), key=lambda p: p.area)


def test_arrows_of_every_family_are_found():
    """Straight and straight+turn arrows of the three head families (triangle, barbed,
    slender) at sizes the standards span (3-5 m, shafts 0.15-0.25 m, heads 0.6-0.9 m):
    most are arrows of their class; before the arrow gate read the standards' ranges, thin
    shafts (0.15 m) were text and arrows under 2.5 m nothing."""
    from semantic_registration.core.synthetic import shapes as drawn

    right, total = 0, 0
    for head in ("triangle", "barbed", "slender"):
        hits = 0
        for length, shaft, width in ((2.4, 0.15, 0.6), (3.0, 0.15, 0.6), (3.0, 0.25, 0.9),
                                     (5.0, 0.15, 0.9), (5.0, 0.25, 0.6)):
            spec = drawn.ArrowSpec(length=length, shaft_w=shaft, head_w=width,
                                   head_l=0.35 * length, head=head)
            for name in ("straight_arrow", "straight_left_arrow", "straight_right_arrow"):
                p = _drawn_arrow(getattr(drawn, name), spec)
                ok = kind(p, CELL) == "arrow" and arrow_class(p, CELL) == class_id(name)
                hits += ok
                total += 1
        assert hits >= 8, head              # of 15 per family
        right += hits
    assert right / total >= 0.7


def test_six_metre_motorway_dashes_are_a_dashed_lane():
    """Dashes as long as a motorway's (6 m, 12 m gaps; measured a pixel longer) are dashes,
    not pieces of a continuous line."""
    mask = np.zeros((_px(1), _px(44)), np.uint8)
    for x0 in (1.0, 19.0, 37.0):
        cv2.rectangle(mask, (_px(x0), _px(0.42)), (_px(x0 + 6.0), _px(0.57)), 1, -1)
    names = {m.class_id for m in classify(_parts(mask), CELL)}
    assert names == {class_id("dashed_lane")}


def test_the_1s_of_a_speed_limit_are_digits_beside_its_0_and_a_lane_dash_is_not():
    """\"110\" elongated along travel: a 1 alone is a line with a flag, a digit only beside
    another digit; the plain dash of a lane line beside the number stays a lane line."""
    mask = np.zeros((_px(5), _px(13)), np.uint8)
    stroke = _px(0.18)
    for y in (1.0, 2.0):                      # the 1s: a stroke, its flag at the top end
        cv2.line(mask, (_px(6.0), _px(y)), (_px(9.0), _px(y)), 1, stroke)
        cv2.line(mask, (_px(9.0), _px(y)), (_px(8.5), _px(y + 0.15)), 1, stroke)
    cv2.rectangle(mask, (_px(6.0), _px(2.8)), (_px(9.0), _px(3.5)), 1, stroke)   # the 0
    cv2.rectangle(mask, (_px(1.0), _px(4.5)), (_px(4.0), _px(4.65)), 1, -1)      # a dash
    markings = classify(_parts(mask.astype(bool)), CELL)
    texts = [m for m in markings if m.class_id == class_id("speed_limit_text")]
    assert len(texts) == 1 and len(texts[0].parts) == 3
    assert {m.class_id for m in markings} == {class_id("speed_limit_text"),
                                              class_id("dashed_lane")}


def test_a_bar_on_the_axis_of_a_line_is_no_stop_line():
    """At coarse cells an edge line merges with the kerb beside it into a bar between two
    crossings; lane lines run into it as they would into a stop line, but it carries on a
    line's axis: the line drawn fat, no stop line. The same bar off that axis is one."""
    def scene(bar_y):
        mask = np.zeros((_px(8), _px(20)), np.uint8)
        cv2.rectangle(mask, (_px(1), _px(1.92)), (_px(9), _px(2.07)), 1, -1)      # the line
        cv2.rectangle(mask, (_px(10), _px(bar_y - 0.22)), (_px(14), _px(bar_y + 0.22)), 1, -1)
        for x in (10.5, 12.0, 13.5):                  # lane lines ending at the bar
            cv2.rectangle(mask, (_px(x), _px(bar_y + 0.4)), (_px(x + 0.15), _px(bar_y + 3.4)),
                          1, -1)
        return {m.class_id for m in classify(_parts(mask), CELL)}
    assert class_id("stop_line") not in scene(2.0)
    assert class_id("stop_line") in scene(3.5)


def test_a_dotted_crossing_is_a_pedestrian_crossing_and_two_rows_a_bicycle_crossing():
    """A dotted crossing's edges are broken lines of blocks as big as a bicycle crossing's
    squares (0.4 × 0.5 m at 1 m pitch), a crossing's depth (3 m) apart; a bicycle crossing
    has two rows 1.6 m apart. The dotted edges of two crossings meeting at a corner of an
    intersection are pedestrian crossings too."""
    def scene(rows, corner=False):
        mask = np.zeros((_px(10), _px(10)), np.uint8)
        for x in rows:
            for y in np.arange(1.0, 9.0, 1.0):
                cv2.rectangle(mask, (_px(x), _px(y)), (_px(x + 0.4), _px(y + 0.5)), 1, -1)
        for x in np.arange(3.0, 9.0, 1.0) if corner else ():
            cv2.rectangle(mask, (_px(x), _px(8.0)), (_px(x + 0.5), _px(8.4)), 1, -1)
        return {m.class_id for m in classify(_parts(mask), CELL)}
    assert scene((2.0, 5.0)) == {class_id("pedestrian_crossing")}
    assert scene((2.0,), corner=True) == {class_id("pedestrian_crossing")}
    assert scene((2.0, 3.6)) == {class_id("bicycle_crossing")}


def test_a_ladder_crossing_is_no_outline_box():
    """A ladder crossing's rails and stripes enclose gaps as big as a waiting zone's inside
    (0.3 m stripes, two worn away: 2.1 × 4.7 m); an outline box's hole is most of its inside."""
    ladder = np.zeros((_px(6), _px(8)), np.uint8)
    for k, x in enumerate(np.arange(1.0, 7.0, 0.8)):
        if k not in (3, 4):
            cv2.rectangle(ladder, (_px(x), _px(0.5)), (_px(x + 0.3), _px(5.5)), 1, -1)
    for y in (0.5, 5.2):
        cv2.rectangle(ladder, (_px(1.0), _px(y)), (_px(6.6), _px(y + 0.3)), 1, -1)
    box = np.zeros((_px(4), _px(5)), np.uint8)
    cv2.rectangle(box, (_px(0.5), _px(0.5)), (_px(4.5), _px(3.0)), 1, _px(0.15))
    assert kind(max(_parts(ladder), key=lambda p: p.area), CELL) != "zone"
    assert kind(max(_parts(box), key=lambda p: p.area), CELL) == "zone"


def test_a_crossing_worn_ragged_is_a_crossing_and_a_bridged_double_line_no_bar():
    """Wear bites into a stripe's edges (seed 1028 of the robustness bench, a 0.45 m zebra):
    its stroke falls below a bar's, and the stripes came out as the characters of a speed
    limit. Wider than any line and solidly filled, they are bars, and five make a crossing.
    Two lines of a double line bridged by paint are as wide and as full, but each keeps its
    line's stroke: no bar."""
    rng = np.random.default_rng(1)
    mask = np.zeros((_px(6), _px(5)), np.uint8)
    for k in range(5):
        y = 1.0 + 0.86 * k
        cv2.rectangle(mask, (_px(1.0), _px(y)), (_px(4.0), _px(y + 0.45)), 1, -1)
        for edge in (y, y + 0.45):
            for x in rng.uniform(1.0, 4.0, 18):
                cv2.circle(mask, (_px(x), _px(edge)), int(rng.integers(3, 7)), 0, -1)
    stripes = _parts(mask.astype(bool))
    assert sum(p.stroke < BAR_STROKE for p in stripes) >= 3
    assert [m.class_id for m in classify(stripes, CELL)] == [class_id("pedestrian_crossing")]
    double = np.zeros((_px(2), _px(8)), np.uint8)
    for y in (0.8, 1.12):
        cv2.rectangle(double, (_px(1.0), _px(y)), (_px(7.0), _px(y + 0.12)), 1, -1)
    for x in np.arange(1.0, 7.0, 0.25):
        cv2.rectangle(double, (_px(x), _px(0.8)), (_px(x + 0.12), _px(1.24)), 1, -1)
    (part,) = _parts(double.astype(bool))
    assert part.width > 0.4 and part.fill > 0.7 and kind(part, CELL) != "bar"


def test_a_lone_digit_in_the_lane_before_a_stop_line_and_the_line_vouch_for_each_other():
    """On a narrow street a number and its stop line may be the only paint, the number's
    other digits under a car: a digit upright to the bar and within its span makes both a
    number and a stop line; the same digit off the bar's span (a strip along the kerb) is
    neither. A faint digit counts beside a bar that is not faint; two faint parts do not
    vouch for each other."""
    def parts(digit_y):
        mask = np.zeros((_px(5), _px(12)), np.uint8)
        cv2.rectangle(mask, (_px(9.8), _px(1.0)), (_px(10.2), _px(3.5)), 1, -1)   # stop line
        cv2.rectangle(mask, (_px(4.0), _px(digit_y)), (_px(7.0), _px(digit_y + 0.8)), 1,
                      _px(0.18))                                                 # a 0
        found = _parts(mask.astype(bool))
        return [p for p in found if kind(p, CELL) == "bar"], \
            [p for p in found if kind(p, CELL) == "text"]

    def names(markings):
        return sorted(m.class_id for m in markings)
    both = sorted([class_id("stop_line"), class_id("speed_limit_text")])
    bar, digit = parts(1.6)
    assert len(bar) == len(digit) == 1
    assert names(classify(bar + digit, CELL)) == both
    assert names(classify(bar, CELL, faint=digit)) == both
    assert names(classify([], CELL, faint=bar + digit)) == []
    bar, digit = parts(3.2)
    assert names(classify(bar + digit, CELL)) == []
