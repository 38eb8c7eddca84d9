"""Batch processing of animation libraries, on this machine or on a Dask or Ray cluster
(docs/batch.md).

>>> import rigkit.batch
>>> summary = rigkit.batch.run("library.json")                      # local process pool
>>> summary = rigkit.batch.run("library.json", cluster="tcp://scheduler:8786")   # Dask
>>> summary = rigkit.batch.run("library.json", cluster="auto", resume=True)       # Ray
>>> summary.failed, summary.results                                  # count, results.csv

A manifest lists inputs (paths, globs, fsspec URLs) and operations (``convert``, ``reduce``,
``retarget`` onto several characters, ``info``); each (input, operation, character) is one task,
one in-process rigkit call on a worker. A failing input is reported and the batch goes on.
"""

from __future__ import annotations

import glob
import os
import time
from dataclasses import dataclass, field

from .executors import DaskExecutor, LocalExecutor, RayExecutor, default_workers, make_executor
from .manifest import ManifestError, Plan, Task, convert_plan, exists, is_url, load_manifest, plan
from .results import COLUMNS, Progress, ResultsWriter, identity, read_previous
from .task import execute

__all__ = [
    "COLUMNS",
    "DaskExecutor",
    "LocalExecutor",
    "ManifestError",
    "Plan",
    "RayExecutor",
    "Summary",
    "Task",
    "convert_plan",
    "default_workers",
    "execute",
    "load_manifest",
    "make_executor",
    "plan",
    "run",
]


@dataclass
class Summary:
    """What a batch did."""

    total: int
    ok: int
    failed: int
    cached: int
    seconds: float
    results: str
    parquet: str | None
    executor: str
    rows: list = field(default_factory=list, repr=False)

    @property
    def errors(self) -> list[str]:
        """``FILE: ELEMENT: problem`` of every failed task."""
        return [r["error"] for r in self.rows if r["status"] == "failed"]

    def line(self) -> str:
        rate = (self.total - self.cached) / self.seconds if self.seconds > 0 else 0.0
        return (f"rigkit batch: {self.total} tasks in {self.seconds:.1f} s ({rate:.1f}/s, {self.executor}): "
                f"{self.ok} ok, {self.failed} failed, {self.cached} unchanged (skipped); results {self.results}")


def _stale_temporaries(out) -> list[str]:
    """Temporary outputs a killed run left (``.NAME.PID.tmp.EXT``), whose process is gone."""
    found = []
    for p in glob.glob(os.path.join(str(out), "**", ".*.tmp*"), recursive=True):
        parts = os.path.basename(p).split(".")
        pid = next((int(x) for x in parts if x.isdigit()), None)
        if pid is not None and pid != os.getpid():
            try:
                os.kill(pid, 0)
                continue  # still running
            except ProcessLookupError:
                pass
            except PermissionError:
                continue
        found.append(p)
    return found


def run(manifest, cluster=None, workers: int | None = None, resume: bool = False, *, results=None,
        out=None, retries: int | None = None, progress: bool = True, executor=None) -> Summary:
    """Runs a manifest (a .json/.toml path or a dict) and returns a :class:`Summary`.

    ``cluster``: None (local process pool of ``workers``, default one per core), ``tcp://HOST:PORT``
    or a ``distributed.Client`` (Dask), ``auto`` or ``ray://HOST:PORT`` (Ray). ``resume``: skip the
    tasks whose previous row (in the results CSV) is ok with the same content key and whose output
    exists; everything else (failed, unfinished, changed) runs again. Rows go to the results CSV
    as they arrive; the manifest is refused (ManifestError) before any work if it is wrong.
    """
    m = manifest if isinstance(manifest, dict) else load_manifest(manifest)
    p = plan(m, out=out, results=results)
    cluster = cluster if cluster is not None else m.get("cluster")
    workers = workers or m.get("workers")
    retries = p.retries if retries is None else retries
    ex = executor or make_executor(cluster, workers, retries)
    started = time.perf_counter()
    previous = read_previous(p.results) if resume else {}
    todo, kept = [], []
    for t in p.tasks:
        prev = previous.get(identity(t.as_dict()))
        if (prev and prev["status"] in ("ok", "cached") and prev["key"] == t.key
                and (t.output is None or exists(t.output))):
            row = dict(prev)
            row["status"] = "cached"
            kept.append(row)
        else:
            todo.append(t)
    if resume and not is_url(str(p.out)):
        for tmp in _stale_temporaries(p.out):
            os.unlink(tmp)
    writer = ResultsWriter(p.results)
    for row in kept:
        writer.write(row)
    bar = Progress(len(todo), enabled=progress)
    ok = failed = 0
    try:
        for row in ex.run([t.as_dict() for t in todo]):
            writer.write(row)
            if row["status"] == "failed":
                failed += 1
                if progress:
                    bar.failure(row["error"])
            else:
                ok += 1
            bar.update(row["status"] == "failed")
    finally:
        bar.close()
        parquet = writer.close()
    return Summary(total=len(p.tasks), ok=ok, failed=failed, cached=len(kept),
                   seconds=time.perf_counter() - started, results=str(p.results),
                   parquet=str(parquet) if parquet else None, executor=getattr(ex, "name", "custom"),
                   rows=writer.rows)
