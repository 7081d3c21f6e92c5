"""Worker processes for work that holds the GIL (LAZ decoding): where they may be started,
and with which Python.

A process of a process pool (a Dask worker, a pool's own worker) is daemonic and may not
start processes of its own; the work then runs in the calling process, as it would on one
core.
"""
import contextlib
import multiprocessing
import os
import sys
from concurrent.futures import ProcessPoolExecutor


def worker_python():
    """The Python to start worker processes with: this process's own. Inside QGIS (an
    embedded interpreter) sys.executable can name another Python found on PATH, whose
    standard library does not match the one running here."""
    exe = sys.executable
    base = os.path.realpath(sys.base_exec_prefix)
    if exe and os.path.realpath(exe).startswith(base + os.sep):
        return exe
    major, minor = sys.version_info[:2]
    return os.path.join(sys.exec_prefix, "bin", f"python{major}.{minor}")


def may_start_processes():
    return not multiprocessing.current_process().daemon


def pool(workers):
    """A ProcessPoolExecutor of `workers` fresh interpreters, all started now (spawned:
    forking a process that runs GDAL, Qt or threads is unsafe)."""
    multiprocessing.set_executable(worker_python())
    executor = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))
    with main_unseen():       # each submit starts one process while none is idle
        for _ in range(workers):
            executor.submit(int)
    return executor


@contextlib.contextmanager
def main_unseen():
    """Processes spawned inside do not import the caller's main script. A spawned child
    imports it to find what was defined there; everything it runs here lives in modules, and
    a script without an `if __name__ == "__main__":` guard would run again in each child,
    and fail there."""
    main = sys.modules["__main__"]
    saved = {k: getattr(main, k) for k in ("__file__", "__spec__") if hasattr(main, k)}
    main.__spec__ = None
    if "__file__" in saved:
        del main.__file__
    try:
        yield
    finally:
        if "__spec__" not in saved:
            del main.__spec__
        for key, value in saved.items():
            setattr(main, key, value)
