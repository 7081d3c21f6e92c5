"""Pass 1 of rasterizing: read the files, keep the usable points, spill them into tiles.

Decoding LAZ is most of the pass, and lazrs holds the GIL while it decodes, so a thread
beside it waits: tiling a chunk came on top of decoding it. So the files are cut into parts
of PART_POINTS points (a LAZ file seeks to a part through its chunk table), and the parts
are read by this process and by worker processes at once, each decoding on one core and
tiling what it decoded into tile files of its own (tiles.TileStore parts). On two cores
reading and tiling 52 M points then take what decoding them with lazrs' two threads takes
(16.0–16.3 s against 15.6–16.0 s; 1.2 times it before). A drive of one part, or a caller
that is itself a worker process (a Dask segment), reads here alone.
"""
import concurrent.futures
from collections import deque
from dataclasses import dataclass

import laspy

from .. import processes, threads
from .ground import is_ground_class, usable
from .lasio import Tally, stream_points
from .tiles import TileStore

PART_POINTS = 1_000_000
QUEUED = 2            # parts handed to each worker ahead, so it never waits for the next
POLL_S = 0.2
# one decoding core per reader: lazrs' own threads would compete with the other readers
ONE_CORE = laspy.LazBackend.Lazrs


@dataclass(frozen=True)
class Part:
    path: str
    start: int
    count: int
    index: int          # its tile files' part number


@dataclass(frozen=True)
class Reading:
    """What every part's reader needs: where to spill, what to keep, how to move it."""
    layout: object          # tiles.TileLayout
    folder: str
    by_class: bool          # keep ASPRS class 2 only
    chunk_size: int
    moving: object = None   # reproject.Reprojection, or None
    one_core: bool = False  # decode on one core (lazrs' single-threaded backend)


def spill(infos, store, by_class, chunk_size, moving, progress):
    """Read the files that reach the store's grid into it; returns the pass's summary."""
    layout = store.layout
    reach = _expanded(layout.grid.bounds, layout.reach)
    wanted = [i for i in infos if _touches(moved_bounds(i.bounds, moving), reach)]
    parts = _parts(wanted)
    workers = threads.THREADS - 1 if processes.may_start_processes() and len(parts) > 1 else 0
    reading = Reading(layout, store.folder, by_class, chunk_size, moving,
                      one_core=workers > 0 or threads.THREADS == 1)
    results = _read(parts, reading, workers, progress)
    tallies, read, kept = {}, 0, 0
    for part, (part_store, tally, n_read, n_kept) in zip(parts, results):
        store.merge(part_store)
        tallies.setdefault(part.path, Tally()).merge(tally)
        read, kept = read + n_read, kept + n_kept
    for info in wanted:
        tallies[info.path].check(info.path, by_class)
    return {"points_read": read, "points_used": kept, "reading_processes": workers + 1,
            "files_skipped": [i.path for i in infos if i not in wanted]}


def moved_bounds(bounds, moving):
    return moving.bounds(bounds) if moving else bounds


def _parts(infos):
    spans = [(i.path, start, min(PART_POINTS, i.point_count - start))
             for i in infos for start in range(0, i.point_count, PART_POINTS)]
    return [Part(*span, k) for k, span in enumerate(spans)]


def _read(parts, reading, workers, progress):
    """Every part's (store, tally, read, kept), in the parts' order: this process reads the
    next part whenever the workers have theirs queued, so no core waits for a worker's
    start-up, and parts are small, so the last ones end close together."""
    total = max(1, sum(p.count for p in parts))
    done = [0]

    def advance(n):
        done[0] += n
        progress.step(done[0] / total)

    progress.step(0.0)
    if not workers:
        return [read_part(p, reading, advance) for p in parts]
    results, todo, running = [None] * len(parts), deque(enumerate(parts)), {}
    pool = processes.pool(workers)
    try:
        while todo or running:
            while todo and len(running) < QUEUED * workers:
                k, part = todo.popleft()
                running[pool.submit(read_part, part, reading)] = k
            if todo:
                k, part = todo.popleft()
                results[k] = read_part(part, reading, advance)
            finished, _ = concurrent.futures.wait(
                running, timeout=0 if todo else POLL_S,
                return_when=concurrent.futures.FIRST_COMPLETED)
            for future in finished:
                k = running.pop(future)
                results[k] = future.result()
                advance(parts[k].count)
            progress.check()
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    return results


def read_part(part, reading, advance=None):
    """(store, tally, points read, points kept) of one part: its usable points (moved into
    the grid's CRS) spilled into tile files of its own."""
    store = TileStore(reading.layout, reading.folder, part.index)
    tally, read, kept = Tally(), 0, 0
    backend = ONE_CORE if reading.one_core and ONE_CORE in laspy.LazBackend.detect_available() \
        else None
    moving = reading.moving
    for points in stream_points(part.path, reading.chunk_size, tally, part.start, part.count,
                                backend):
        keep = usable(points)
        if reading.by_class:
            keep &= is_ground_class(points)
        x, y = moving.xy(points.x, points.y) if moving else (points.x, points.y)
        fields = (x, y, points.z, points.intensity)
        if not keep.all():      # copy only when a point goes
            fields = [f[keep] for f in fields]
        store.add(*fields)
        read, kept = read + len(points), kept + len(fields[0])
        if advance:
            advance(len(points))
    return store, tally, read, kept


def _expanded(bounds, d):
    return (bounds[0] - d, bounds[1] - d, bounds[2] + d, bounds[3] + d)


def _touches(a, b):
    return a[0] <= b[2] and b[0] <= a[2] and a[1] <= b[3] and b[1] <= a[3]
