"""Sizes of road markings across the world's standards: the ranges the classical rules are
built on, in metres, each as (smallest, largest) painted.

One table, so that the rules follow documented ranges rather than one generator's numbers
(and so it can be merged into a shared core/standards.py that the generator draws from).
Sources (the figures that anchor each range; ranges are rounded outwards, since a rule
must accept worn, re-painted and locally varied paint, and should be checked against the
documents before they are quoted elsewhere):
  US  MUTCD 2009, part 3: lines 4-6 in (wide lines twice that); broken lines 10 ft dashes,
      30 ft gaps; stop lines 12-24 in; crosswalk bars 12-24 in wide, 12-60 in apart;
      lane-use arrows about 8 ft long on urban streets, much longer on fast roads.
  DE  RMS (Richtlinien fuer die Markierung von Strassen): lines 0.12-0.30 m; dashes 3 m /
      gaps 6 m in towns, 6 m / 12 m on motorways; stop lines 0.50 m; zebra stripes 0.50 m;
      arrows 5 m in towns, 7.5 m on motorways.
  FR  IISR, 7th part: widths in multiples of u (5-7.5 cm); dashes 3 m / gaps 10 m (T1);
      stop lines 0.50 m; zebra stripes 0.50 m; arrows 4-7.5 m.
  TW  Taiwan's rules on traffic signs and markings (the paper's data): lines 0.10-0.15 m;
      lane dashes 4 m / gaps 6 m; stop lines 0.30-0.40 m; crossing stripes 0.40 m; arrows
      about 5 m; bicycle-crossing squares 0.40 m.
  JP  expressway lane lines 8 m / gaps 12 m.
  CN  GB 5768.3: lines 0.10-0.20 m; dashes 2-6 m / gaps 4-9 m; zebra stripes 0.40-0.45 m;
      arrows 3-9 m; numerals several metres tall.
"""

LINE_WIDTH = (0.10, 0.30)        # longitudinal lines, normal to wide
DASH_LENGTH = (1.0, 8.0)         # lane-line dashes (JP expressways 8 m)
DASH_GAP = (2.0, 12.0)           # gaps between them
DOUBLE_GAP = (0.10, 0.30)        # between the two lines of a double line
BAR_WIDTH = (0.20, 0.60)         # stop lines and crossing stripes
STOP_LENGTH = (2.5, 15.0)        # a lane at least, a carriageway at most
STRIPE_LENGTH = (1.8, 6.0)       # crossing stripes (the crossing's width)
STRIPE_PITCH = (0.6, 2.1)        # centre to centre: zebra 0.8-1.2 m, US ladders to 60 in
SQUARE_SIZE = (0.3, 0.6)         # bicycle-crossing squares (elephant's feet)
SQUARE_PITCH = (0.6, 1.5)        # centre to centre within a row
SQUARE_ROWS = (1.2, 3.0)         # centre to centre between the two rows
ARROW_LENGTH = (1.5, 9.0)        # lane-use arrows, tail to tip (small urban to CN 9 m)
ARROW_SHAFT = (0.10, 0.45)       # width of an arrow's shaft
ARROW_HEAD = (0.45, 1.8)         # width of a straight arrow's head at its base
DIGIT_HEIGHT = (1.2, 6.0)        # painted numerals, along travel
DIGIT_STROKE = (0.08, 0.30)
BOX_SIZE = (2.0, 10.0)           # waiting zones and bike boxes, each side
