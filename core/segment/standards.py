"""Sizes of road markings across the world's standards, as the classical rules read them:
(smallest, largest) painted, in metres.

Most come from the shared table core/standards.py (its ENVELOPE: the union over the east
Asian, European and North American families the generator draws from, with its sources);
the few it has no entry for are kept here, with the documents they come from (ranges
rounded outwards: worn, re-painted and locally varied paint must pass):
  STOP_LENGTH   half a narrow street (a 2.75 m lane less 0.3 m to the kerb and 0.2 m to
                the centre: 2.25 m, rounded down for worn ends) to a carriageway (15 m);
  STRIPE_PITCH  zebra stripes 0.8-1.2 m centre to centre (DE RMS, FR IISR, TW), US
                MUTCD crosswalk bars 12-24 in wide at up to 60 in gaps (2.1 m);
  SQUARE_ROWS   the two rows of a bicycle crossing's squares, 1.2-3.0 m apart;
  BOX_SIZE      motorcycle waiting zones and bike boxes, 2-10 m a side;
  DIGIT_HEIGHT  painted numerals 1.2 m (small urban) to 6 m (CN GB 5768.3 fast roads).
A rule that needs the largest arrow adds a margin for blur and the pixel staircase
(ARROW_MAX).
"""
from ..standards import ENVELOPE


def _envelope(name):
    r = ENVELOPE[name]
    return (r.lo, r.hi)


LINE_WIDTH = _envelope("line_width")           # longitudinal lines, normal to wide
DASH_LENGTH = _envelope("dash_length")         # lane-line dashes
DASH_GAP = _envelope("dash_gap")               # gaps between them
DOUBLE_GAP = _envelope("double_line_gap")      # between the two lines of a double line
BAR_WIDTH = (min(_envelope("stop_width")[0], _envelope("crossing_stripe_width")[0]),
             max(_envelope("stop_width")[1], _envelope("crossing_stripe_width")[1]))
STOP_LENGTH = (2.1, 15.0)        # half a narrow street at least, a carriageway at most
STRIPE_LENGTH = _envelope("crossing_length")  # crossing stripes (the crossing's depth)
STRIPE_PITCH = (0.6, 2.1)        # centre to centre: zebra 0.8-1.2 m, US ladders to 60 in
SQUARE_SIZE = _envelope("bike_square")         # bicycle-crossing squares
SQUARE_ROWS = (1.2, 3.0)         # centre to centre between the two rows
ARROW_LENGTH = _envelope("arrow_length")       # lane-use arrows, tail to tip
ARROW_MAX = ARROW_LENGTH[1] + 0.5              # m: the longest, as measured (blur, staircase)
ARROW_SHAFT = _envelope("arrow_shaft_width")   # width of an arrow's shaft
ARROW_HEAD = _envelope("arrow_head_width")     # width of a head at its base
DIGIT_HEIGHT = (1.2, 6.0)        # painted numerals, along travel
DIGIT_STROKE = _envelope("text_stroke")
DIGIT_MAX = DIGIT_HEIGHT[1] + 0.5              # m: the tallest, as measured (blur, staircase)
BOX_SIZE = (2.0, 10.0)           # waiting zones and bike boxes, each side
