"""What a worker runs for one task: one in-process rigkit call (``_rigkit.batch_task``), timed,
its failure caught and turned into a row. The same function for every executor."""

from __future__ import annotations

import json
import os
import socket
import tempfile
import time

FIGURES = ("frames", "joints", "clips", "duration", "keys", "keys_before", "keys_after",
           "max_error", "scale", "mapped", "unmapped")


def _local_copy(url: str):
    """A URL input fetched to a temporary file with the same suffix (fsspec)."""
    from .manifest import read_bytes

    suffix = os.path.splitext(url)[1]
    fd, tmp = tempfile.mkstemp(suffix=suffix, prefix="rigkit-batch-")
    with os.fdopen(fd, "wb") as f:
        f.write(read_bytes(url))
    return tmp


def execute(task: dict) -> dict:
    """Runs ``task`` (a :class:`Task` as a dict) and returns its result row; never raises for a
    bad input: the row's status is ``failed`` and ``error`` says ``FILE: ELEMENT: problem``."""
    from .._rigkit import RigkitError, batch_task

    from .manifest import is_url

    started = time.perf_counter()
    row = {k: task[k] for k in ("index", "input", "operation", "character", "output", "key")}
    row.update(status="ok", error="", worker=f"{socket.gethostname()}:{os.getpid()}")
    local, tmp = task["input"], None
    if local.startswith("file://"):
        local = local[len("file://"):]
    call = 0.0
    try:
        if is_url(local):
            tmp = local = _local_copy(local)
        t0 = time.perf_counter()
        try:
            figures = json.loads(batch_task(task["operation"], local, task["output"], task["options"]))
        finally:
            call = time.perf_counter() - t0
        row.update({k: figures[k] for k in FIGURES if k in figures})
    except BaseException as e:  # noqa: BLE001 - pyo3's PanicException is a BaseException
        if isinstance(e, (KeyboardInterrupt, SystemExit)):
            raise
        message = str(e)
        if tmp:
            message = message.replace(tmp, task["input"])
        if not isinstance(e, (RigkitError, OSError)):
            message = f"{task['input']}: {task['operation']}: {type(e).__name__}: {message}"
        row.update(status="failed", error=message)
    finally:
        if tmp:
            os.unlink(tmp)
    row["call_seconds"] = call
    row["seconds"] = time.perf_counter() - started
    return row
