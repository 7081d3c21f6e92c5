"""Atomic outputs: write to a temporary sibling, rename on success, remove on failure.

A cancelled or failed run therefore leaves no half-written file under the final name.
"""
import contextlib
import json
import os
import shutil
import tempfile

from .errors import InputError


def check_not_input(output, inputs):
    """Refuse an output path that is one of the inputs (we never write over an input)."""
    out = os.path.realpath(output)
    for path in inputs:
        if path and os.path.realpath(path) == out:
            raise InputError(f"output {output} is also an input; choose another output path")


@contextlib.contextmanager
def atomic_path(final_path):
    """Yield a temporary path beside `final_path`; rename it into place if the block succeeds.

    The temporary name keeps the extension, so drivers that pick a format from it still work.
    """
    final_path = os.fspath(final_path)
    folder = os.path.dirname(os.path.abspath(final_path)) or "."
    os.makedirs(folder, exist_ok=True)
    base, ext = os.path.splitext(os.path.basename(final_path))
    fd, tmp = tempfile.mkstemp(prefix=f".{base}.", suffix=f".part{ext}", dir=folder)
    os.close(fd)
    os.remove(tmp)  # drivers such as GPKG refuse to open an existing empty file
    try:
        yield tmp
        os.replace(tmp, final_path)
        # GDAL keeps what the format cannot hold (a band's category names) in a sidecar
        if os.path.exists(tmp + ".aux.xml"):
            os.replace(tmp + ".aux.xml", final_path + ".aux.xml")
    finally:
        _remove(tmp)
        for side in (tmp + ".aux.xml", tmp + "-journal", tmp + "-wal", tmp + "-shm"):
            _remove(side)


def write_text(path, text):
    """Write a text file atomically."""
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)


def write_json(path, doc, default=None):
    """Write a JSON document atomically, indented; `default` as for json.dump."""
    write_text(path, json.dumps(doc, indent=2, default=default))


def _remove(path):
    if os.path.isdir(path):
        shutil.rmtree(path, ignore_errors=True)
    elif os.path.exists(path):
        os.remove(path)
