"""The one class table of the plugin, shared by both sensors (the paper's 13 classes).

Id 0 is background. `anchor` is False for long lines, whose points slide along the line and
so make poor tie points (the paper's observation).
"""
from dataclasses import dataclass


@dataclass(frozen=True)
class MarkingClass:
    id: int
    name: str
    label: str
    color: tuple  # RGB 0..255, used for semantic rasters and styled layers
    anchor: bool


CLASSES = (
    MarkingClass(1, "straight_arrow", "Straight arrow", (230, 25, 75), True),
    MarkingClass(2, "straight_left_arrow", "Straight + left arrow", (245, 130, 48), True),
    MarkingClass(3, "straight_right_arrow", "Straight + right arrow", (255, 225, 25), True),
    MarkingClass(4, "left_right_arrow", "Left + right arrow", (210, 245, 60), True),
    MarkingClass(5, "pedestrian_crossing", "Pedestrian crossing", (60, 180, 75), True),
    MarkingClass(6, "bicycle_crossing", "Bicycle crossing", (70, 240, 240), True),
    MarkingClass(7, "dashed_lane", "Dashed lane line", (0, 130, 200), True),
    MarkingClass(8, "edge_line", "Edge line", (145, 30, 180), False),
    MarkingClass(9, "motorcycle_waiting_zone", "Motorcycle waiting zone", (240, 50, 230), True),
    MarkingClass(10, "stop_line", "Stop line", (250, 190, 212), True),
    MarkingClass(11, "directional_restriction_line", "Directional restriction line",
                 (0, 128, 128), False),
    MarkingClass(12, "no_parking_line", "No-parking line", (170, 110, 40), False),
    MarkingClass(13, "speed_limit_text", "Speed-limit text", (128, 0, 0), True),
)

BY_ID = {c.id: c for c in CLASSES}
BY_NAME = {c.name: c for c in CLASSES}


def class_id(name):
    """Id of a class given its name; KeyError names the valid ones."""
    try:
        return BY_NAME[name].id
    except KeyError:
        raise KeyError(f"unknown marking class {name!r}; known: {', '.join(BY_NAME)}") from None
