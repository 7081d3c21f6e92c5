"""Work items on a few threads, their results taken in order.

OpenCV, GDAL and numpy's large-array loops release the GIL, so two threads keep the
machine's two cores busy on the window-by-window stages. A GDAL dataset must not be read
from two threads at once: each thread opens its own (PerThread).
"""
import os
import threading
from collections import deque
from concurrent.futures import ThreadPoolExecutor

THREADS = min(2, os.cpu_count() or 1)


def in_order(fn, items, threads, name):
    """fn(item) for each of `items`, yielded in their order, with at most one item more than
    `threads` started and not yet taken (a result may be a whole window: memory stays
    bounded). Leaving the loop early (an error, a cancel) starts no further item."""
    pool = ThreadPoolExecutor(max(1, threads), thread_name_prefix=name)
    pending = deque()
    try:
        for item in items:
            pending.append(pool.submit(fn, item))
            if len(pending) > threads:
                yield pending.popleft().result()
        while pending:
            yield pending.popleft().result()
    finally:
        pool.shutdown(cancel_futures=True)


class PerThread:
    """open() called once in each thread that asks for it (get)."""

    def __init__(self, open_):
        self.open, self.local = open_, threading.local()

    def get(self):
        if not hasattr(self.local, "value"):
            self.local.value = self.open()
        return self.local.value
