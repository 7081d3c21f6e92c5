"""Free layouts, whose road is not a corridor along x: curves and roundabouts."""

BUILDERS = {}
