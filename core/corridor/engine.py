"""Run the segments' tasks: on dask.distributed when it is installed, else one by one.

Dask: a LocalCluster of single-threaded worker processes sized to the machine, or an existing
cluster at `scheduler` (the same code path after connecting). Either way a task that raises is
retried once; one that fails twice is reported as an error and the others carry on. Progress
is per finished segment; a cancel stops waiting and cancels what has not run.
"""
import multiprocessing
import os
import time
import traceback

from .. import processes
from ..errors import Cancelled, InputError
from ..progress import NO_PROGRESS

ENGINES = ("auto", "dask", "sequential")
POLL_S = 0.5


def dask_available():
    try:
        import distributed  # noqa: F401
    except ImportError:
        return False
    return True


def run_tasks(fn, specs, engine="auto", workers=0, scheduler="", progress=NO_PROGRESS,
              on_result=None):
    """Run fn(spec) for every spec; returns (results in spec order, engine description).

    A spec whose task failed twice gets {"status": "error", "reason": …} as its result.
    `on_result(result)` is called as each one arrives (e.g. to update the manifest)."""
    if engine not in ENGINES:
        raise InputError(f"unknown engine {engine!r}; use one of {', '.join(ENGINES)}")
    on_result = on_result or (lambda r: None)
    if not specs:
        return [], {"engine": "none: nothing left to run"}
    if engine == "sequential" or (engine == "auto" and not scheduler and not dask_available()):
        return _sequential(fn, specs, progress, on_result), {"engine": "sequential"}
    if not dask_available():
        raise InputError("Dask is not installed: install dask[distributed] (Plugins › Semantic "
                         "Registration › Install Python packages…) or choose the sequential "
                         "engine")
    return _dask(fn, specs, workers, scheduler, progress, on_result)


def _sequential(fn, specs, progress, on_result):
    results = []
    for i, spec in enumerate(specs):
        progress.check()
        results.append(_twice(fn, spec))
        on_result(results[-1])
        progress.set((i + 1) / len(specs))
    return results


def _twice(fn, spec):
    """fn(spec), retried once; a second failure becomes an error result."""
    for attempt in (1, 2):
        try:
            return fn(spec)
        except Cancelled:
            raise
        except Exception as exc:  # noqa: BLE001 (any failure of one segment is reported)
            if attempt == 2:
                return _error(spec, "".join(traceback.format_exception_only(type(exc), exc)))


def _error(spec, reason):
    seg = spec["segment"]
    return {"index": seg["index"], "lo": seg["lo"], "hi": seg["hi"], "folder": spec["folder"],
            "status": "error", "verdict": "error", "reason": reason.strip()}


def _dask(fn, specs, workers, scheduler, progress, on_result):
    from distributed import Client, LocalCluster

    cluster = None
    multiprocessing.set_executable(processes.worker_python())
    if scheduler:
        client = Client(scheduler, timeout="20s")
    else:
        n = workers or min(os.cpu_count() or 1, max(1, len(specs)))
        with processes.main_unseen():
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=40)
        client = Client(cluster)
        client.run(_one_thread)
    try:
        about = {"engine": "dask", "scheduler": scheduler or "local",
                 "workers": len(client.scheduler_info()["workers"])}
        return _gather(client, fn, specs, progress, on_result), about
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _one_thread():
    """A local cluster has a worker per core: OpenCV's pool and the stages' own threads
    (core/threads.py, whose count onnxruntime's sessions take too) would oversubscribe them."""
    import cv2

    from .. import threads

    cv2.setNumThreads(1)
    threads.THREADS = 1


def _gather(client, fn, specs, progress, on_result):
    futures = {client.submit(fn, spec, retries=1, pure=False,
                             key=f"segment-{spec['segment']['index']}-{time.time_ns()}"): i
               for i, spec in enumerate(specs)}
    results, pending = [None] * len(specs), set(futures)
    try:
        while pending:
            progress.check()
            for fut in [f for f in pending if f.done()]:
                pending.discard(fut)
                i = futures[fut]
                results[i] = fut.result() if fut.status == "finished" else \
                    _error(specs[i], f"failed twice: {fut.exception()!r}")
                on_result(results[i])
                progress.set(1 - len(pending) / len(specs))
            if pending:
                time.sleep(POLL_S)
    finally:
        client.cancel(list(pending))
    return results
