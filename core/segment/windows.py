"""Windows that partition a raster into cores, each read with a halo of context around it.

A marking that crosses a core's edge lies whole inside the halo of both windows, so each
window classifies it from its full shape and writes only its own core.
"""
from dataclasses import dataclass


@dataclass(frozen=True)
class Window:
    core: tuple          # (col0, row0, cols, rows) written by this window
    read: tuple          # (col0, row0, cols, rows) read: the core and its halo, inside the raster

    @property
    def core_in_read(self):
        """Slices of the core inside the read window's arrays."""
        dc, dr = self.core[0] - self.read[0], self.core[1] - self.read[1]
        return slice(dr, dr + self.core[3]), slice(dc, dc + self.core[2])


def core_windows(grid, core, halo):
    """Windows of `core` px cores (smaller at the far edges) with `halo` px of context."""
    for row0 in range(0, grid.height, core):
        for col0 in range(0, grid.width, core):
            cols, rows = min(core, grid.width - col0), min(core, grid.height - row0)
            c0, r0 = max(0, col0 - halo), max(0, row0 - halo)
            c1, r1 = min(grid.width, col0 + cols + halo), min(grid.height, row0 + rows + halo)
            yield Window((col0, row0, cols, rows), (c0, r0, c1 - c0, r1 - r0))
