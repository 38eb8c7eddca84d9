"""What a worker runs for one task: one in-process rigkit call (``_rigkit.batch_task``), timed,
its failure caught and turned into a row. The same function for every executor."""

from __future__ import annotations

import json
import os
import shutil
import socket
import tempfile
import time

FIGURES = ("frames", "joints", "clips", "duration", "keys", "keys_before", "keys_after",
           "max_error", "scale", "mapped", "unmapped", "upright", "foot_error", "meshes", "vertices",
           "points", "inputs", "method")


def _local_copy(url: str, data: bytes | None = None):
    """A URL input fetched (fsspec), or ``data`` given for it, written to a temporary folder under
    its own file name: the name is data (a BVH clip is named after its file), so the output is the
    same as from the file itself."""
    from .manifest import read_bytes

    folder = tempfile.mkdtemp(prefix="rigkit-batch-in-")
    path = os.path.join(folder, url.replace("\\", "/").rsplit("/", 1)[-1])
    with open(path, "wb") as f:
        f.write(read_bytes(url) if data is None else data)
    return path


def _upload(local: str, url: str) -> None:
    """A finished output put at its URL in one piece (an object store shows it only once whole)."""
    import fsspec

    fs, path = fsspec.core.url_to_fs(url)
    parent = path.rsplit("/", 1)[0]
    if parent and not fs.exists(parent):
        try:
            fs.makedirs(parent, exist_ok=True)
        except OSError:
            pass  # object stores have no folders to make
    fs.put_file(local, path)


def worker_id() -> str:
    """This process as the results table names it: ``host:pid``."""
    return f"{socket.gethostname()}:{os.getpid()}"


def hold_if_asked(task: dict) -> None:
    """Fault injection for the worker-loss tests. With ``RIGKIT_BATCH_HOLD=DIR:PATTERN`` in the
    worker's environment, the first attempt of a task whose ``"INPUT OPERATION CHARACTER"``
    contains ``PATTERN`` creates ``DIR/held-INDEX-0`` (exclusively, so only one attempt does),
    writes this worker's ``host:pid`` and a newline there half a second later, and waits, up to 300 s, to be killed;
    later attempts run normally. ``PATTERN`` starting with ``*`` holds every attempt (files
    ``held-INDEX-1``, ``-2``, ...), to reach the retry limit."""
    hold = os.environ.get("RIGKIT_BATCH_HOLD")
    if not hold:
        return
    folder, _, pattern = hold.rpartition(":")
    every = pattern.startswith("*")
    pattern = pattern.lstrip("*")
    if not folder or pattern not in f"{task['input']} {task['operation']} {task['character']}":
        return
    for attempt in range(100 if every else 1):
        try:
            fd = os.open(os.path.join(folder, f"held-{task['index']}-{attempt}"),
                         os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            continue  # an earlier attempt's
        time.sleep(0.5)  # the executor's record of this attempt (sent beside the work) goes out first
        os.write(fd, (worker_id() + "\n").encode())  # the reader waits for the newline
        os.close(fd)
        time.sleep(300)
        return


def execute(task: dict, character: bytes | None = None) -> dict:
    """Runs ``task`` (a :class:`Task` as a dict) and returns its result row; never raises for a
    bad input: the row's status is ``failed`` and ``error`` says ``FILE: ELEMENT: problem``.
    ``character``: the retarget character's file content when the executor shipped it (Ray's
    object store), used instead of reading the file named in the options."""
    from .._rigkit import RigkitError, batch_task

    from .manifest import is_url

    started = time.perf_counter()
    row = {k: task[k] for k in ("index", "input", "operation", "character", "output", "key")}
    row.update(status="ok", error="", worker=worker_id())
    hold_if_asked(task)
    local, tmp = task["input"], None
    if local.startswith("file://"):
        local = local[len("file://"):]
    output, options, names = task["output"], task["options"], {}
    call = 0.0
    try:
        if is_url(local):
            tmp = local = _local_copy(local)
            names[tmp] = task["input"]
        onto = json.loads(options).get("onto") if task["character"] else None
        if onto and (character is not None or is_url(onto)):  # shipped, or fetched from its URL
            copy = _local_copy(onto, character)
            names[copy] = onto
            options = json.dumps(dict(json.loads(options), onto=copy), sort_keys=True)
        if output and is_url(output):  # written here, uploaded whole
            folder = tempfile.mkdtemp(prefix="rigkit-batch-out-")
            output = os.path.join(folder, output.rsplit("/", 1)[-1])
            names[output] = task["output"]
        t0 = time.perf_counter()
        try:
            figures = json.loads(batch_task(task["operation"], local, output, options))
        finally:
            call = time.perf_counter() - t0
        if output != task["output"]:
            _upload(output, task["output"])
        row.update({k: figures[k] for k in FIGURES if k in figures})
    except BaseException as e:  # noqa: BLE001 - pyo3's PanicException is a BaseException
        if isinstance(e, (KeyboardInterrupt, SystemExit)):
            raise
        message = str(e)
        for local_name, name in names.items():
            message = message.replace(local_name, name)
        if not isinstance(e, (RigkitError, OSError)):
            message = f"{task['input']}: {task['operation']}: {type(e).__name__}: {message}"
        row.update(status="failed", error=message)
    finally:
        for local_name in names:  # each in a temporary folder of its own
            shutil.rmtree(os.path.dirname(local_name), ignore_errors=True)
    row["call_seconds"] = call
    row["seconds"] = time.perf_counter() - started
    return row
