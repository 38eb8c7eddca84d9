"""Where the tasks run: a local pool of worker processes (the default), a Dask cluster or a Ray
cluster. Each executor takes task dicts and yields result rows as they finish; every one calls
:func:`rigkit.batch.task.execute`, so the outputs are the same bytes wherever they were made."""

from __future__ import annotations

import collections
import json
import os
import select
import subprocess
import sys
from typing import Iterable, Iterator

from .manifest import read_bytes
from .task import execute


def default_workers() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def _lost(task: dict, attempts: int, why: str) -> dict:
    row = {k: task[k] for k in ("index", "input", "operation", "character", "output", "key")}
    row.update(status="failed", attempts=attempts, seconds=0.0, call_seconds=0.0, worker="",
               error=f"{task['input']}: {task['operation']}: {why}")
    return row


class LocalExecutor:
    """``workers`` processes on this machine (``python -m rigkit.batch.worker``, one task at a
    time each, JSON lines over pipes; ``RAYON_NUM_THREADS=1`` in each, the pool being the
    parallelism). A worker that dies mid-task (killed, crashed) is replaced and its task given
    to another, up to ``retries`` times; the driver knows which task each worker holds, so
    every task is counted exactly once."""

    name = "local"

    def __init__(self, workers: int | None = None, retries: int = 2):
        self.workers = workers or default_workers()
        if self.workers < 1:
            raise ValueError(f"workers: {self.workers} must be at least 1")
        self.retries = retries
        self.pids: list[int] = []

    def _spawn(self):
        import rigkit

        env = dict(os.environ)
        env.setdefault("RAYON_NUM_THREADS", "1")
        here = os.path.dirname(os.path.dirname(os.path.abspath(rigkit.__file__)))
        env["PYTHONPATH"] = os.pathsep.join([here] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
        p = subprocess.Popen([sys.executable, "-m", "rigkit.batch.worker"], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, env=env, text=True, bufsize=1)
        self.pids.append(p.pid)
        return p

    def run(self, tasks: Iterable[dict]) -> Iterator[dict]:
        pending = collections.deque(tasks)
        if not pending:
            return
        attempts: dict[int, int] = collections.defaultdict(int)
        procs = [self._spawn() for _ in range(min(self.workers, len(pending)))]
        holding: list[dict | None] = [None] * len(procs)

        def send(i, task):
            holding[i] = task
            try:
                procs[i].stdin.write(json.dumps(task) + "\n")
                procs[i].stdin.flush()
            except (BrokenPipeError, OSError):
                pass  # it died: its stdout reaches EOF, handled below

        try:
            for i in range(len(procs)):
                if pending:
                    send(i, pending.popleft())
            while any(t is not None for t in holding):
                by_fd = {procs[i].stdout.fileno(): i for i, t in enumerate(holding) if t is not None}
                ready, _, _ = select.select(list(by_fd), [], [])
                for fd in ready:
                    i = by_fd[fd]
                    task = holding[i]
                    line = procs[i].stdout.readline()
                    if line:
                        row = json.loads(line)
                        row["attempts"] = attempts[task["index"]] + 1
                        holding[i] = None
                        yield row
                        if pending:
                            send(i, pending.popleft())
                        continue
                    # EOF: the worker died holding `task`.
                    code = procs[i].wait()
                    procs[i].stdout.close()
                    attempts[task["index"]] += 1
                    procs[i] = self._spawn()
                    holding[i] = None
                    if attempts[task["index"]] > self.retries:
                        yield _lost(task, attempts[task["index"]],
                                    f"worker lost {attempts[task['index']]} times (last exit code {code})")
                        if pending:
                            send(i, pending.popleft())
                    else:
                        send(i, task)
        finally:
            for p in procs:
                try:
                    p.stdin.close()
                except OSError:
                    pass
            for p in procs:
                try:
                    p.wait(timeout=5)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
                p.stdout.close()


class DaskExecutor:
    """A ``dask.distributed`` cluster (``tcp://HOST:PORT``, or a ``distributed.Client``). Tasks
    that raise are retried ``retries`` times; a task whose worker dies is rescheduled by the
    scheduler (its ``allowed-failures`` setting bounds how often)."""

    name = "dask"

    def __init__(self, cluster, retries: int = 2):
        self.cluster = cluster
        self.retries = retries

    def run(self, tasks: Iterable[dict]) -> Iterator[dict]:
        try:
            from distributed import Client, as_completed
        except ImportError as e:
            raise RuntimeError("cluster: Dask needs dask.distributed: pip install './crates/rigkit-python[dask]'") from e
        tasks = list(tasks)
        if not tasks:
            return
        own = not hasattr(self.cluster, "submit")
        client = Client(self.cluster) if own else self.cluster
        try:
            keys = [f"rigkit-batch-{t['index']}-{t['key'][:16]}" for t in tasks]
            futures = client.map(execute, tasks, key=keys, pure=False, retries=self.retries)
            by_key = dict(zip(keys, tasks))
            for fut in as_completed(futures):
                try:
                    row = fut.result()
                    row["attempts"] = 1
                except Exception as e:  # KilledWorker and the like: the task itself never raises
                    row = _lost(by_key[fut.key], self.retries + 1, f"{type(e).__name__}: {e}")
                fut.release()
                yield row
        finally:
            if own:
                client.close()


class RayExecutor:
    """A Ray cluster: ``auto`` (the one ``ray start`` runs here, or RAY_ADDRESS), ``ray://HOST:PORT``
    (Ray Client) or ``ray:HOST:PORT`` (a head's GCS address). Each task is a remote function
    with ``max_retries``: a worker that dies mid-task has its task run again elsewhere."""

    name = "ray"

    def __init__(self, address: str, retries: int = 2):
        self.address = address
        self.retries = retries

    def run(self, tasks: Iterable[dict]) -> Iterator[dict]:
        try:
            import ray
        except ImportError as e:
            raise RuntimeError("cluster: Ray needs ray: pip install './crates/rigkit-python[ray]'") from e
        tasks = list(tasks)
        if not tasks:
            return
        own = not ray.is_initialized()
        if own:
            ray.init(address=self.address, log_to_driver=False, logging_level="ERROR")
        try:
            remote = ray.remote(num_cpus=1, max_retries=self.retries)(execute)
            # Each character put in the object store once; its tasks get the reference (Ray hands
            # the worker the bytes), so workers need no shared file system for the characters.
            characters = {}
            for t in tasks:
                onto = json.loads(t["options"]).get("onto") if t["character"] else None
                if onto and onto not in characters:
                    characters[onto] = ray.put(read_bytes(onto))
            self.characters_put = len(characters)
            refs = {}
            for t in tasks:
                onto = json.loads(t["options"]).get("onto") if t["character"] else None
                refs[remote.remote(t, characters[onto]) if onto else remote.remote(t)] = t
            while refs:
                done, _ = ray.wait(list(refs), num_returns=min(len(refs), 32), timeout=0.2)
                for ref in done:
                    task = refs.pop(ref)
                    try:
                        row = ray.get(ref)
                        row["attempts"] = 1
                    except Exception as e:  # the worker died more often than max_retries
                        row = _lost(task, self.retries + 1, f"{type(e).__name__}: {e}")
                    yield row
        finally:
            if own:
                ray.shutdown()


def make_executor(cluster=None, workers: int | None = None, retries: int = 2):
    """The executor for ``cluster``: None/"local" (process pool of ``workers``), ``tcp://...``
    or a ``distributed.Client`` (Dask), ``auto``/``ray://...``/``ray:HOST:PORT`` (Ray)."""
    if cluster is None or cluster == "local":
        return LocalExecutor(workers, retries)
    if hasattr(cluster, "submit") and hasattr(cluster, "scheduler_info"):
        return DaskExecutor(cluster, retries)
    if isinstance(cluster, str):
        if cluster.startswith(("tcp://", "tls://", "inproc://")):
            return DaskExecutor(cluster, retries)
        if cluster.startswith("dask://"):
            return DaskExecutor("tcp://" + cluster[len("dask://"):], retries)
        if cluster == "auto" or cluster.startswith("ray://"):
            return RayExecutor(cluster, retries)
        if cluster.startswith("ray:"):
            return RayExecutor(cluster[len("ray:"):], retries)
    raise ValueError(
        f"cluster: '{cluster}' is not local, tcp://HOST:PORT (Dask), ray://HOST:PORT, ray:HOST:PORT or auto (Ray)"
    )
