"""Where the tasks run: a local pool of worker processes (the default), a Dask cluster or a Ray
cluster. Each executor takes task dicts and yields result rows as they finish; every one calls
:func:`rigkit.batch.task.execute`, so the outputs are the same bytes wherever they were made."""

from __future__ import annotations

import collections
import json
import os
import select
import socket
import subprocess
import sys
import threading
import time
import uuid
from typing import Iterable, Iterator

from .manifest import read_bytes
from .task import execute, worker_id


def default_workers() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def _lost(task: dict, attempts: int, why: str, workers: list | None = None) -> dict:
    row = {k: task[k] for k in ("index", "input", "operation", "character", "output", "key")}
    row.update(status="failed", attempts=attempts, seconds=0.0, call_seconds=0.0, worker="",
               workers=";".join(workers or []), error=f"{task['input']}: {task['operation']}: {why}")
    return row


def _tried(row: dict, workers: list) -> dict:
    """``row`` with ``attempts`` and ``workers`` (every attempt's ``host:pid``, in order) from
    the executor's record of who started the task; the row's own worker when none was seen."""
    workers = list(workers) or [row.get("worker", "")]
    row["attempts"] = len(workers)
    row["workers"] = ";".join(workers)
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
        tried: dict[int, list] = collections.defaultdict(list)  # index -> host:pid of each attempt
        host = socket.gethostname()
        procs = [self._spawn() for _ in range(min(self.workers, len(pending)))]
        holding: list[dict | None] = [None] * len(procs)

        def send(i, task):
            holding[i] = task
            tried[task["index"]].append(f"{host}:{procs[i].pid}")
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
                        row = _tried(json.loads(line), tried.pop(task["index"]))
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
                                    f"worker lost {attempts[task['index']]} times (last exit code {code})",
                                    tried.pop(task["index"]))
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


def _dask_execute(task: dict, topic: str) -> dict:
    """A Dask task: tells the scheduler which worker starts this attempt (an event on ``topic``,
    queued on the worker's stream to the scheduler before the work, so the driver gets it before
    this attempt's result; not awaited: a worker that dies within milliseconds of starting may
    go unrecorded), then runs it."""
    from distributed import get_worker

    get_worker().log_event(topic, {"index": task["index"], "process": worker_id()})
    return execute(task)


class DaskExecutor:
    """A ``dask.distributed`` cluster (``tcp://HOST:PORT``, or a ``distributed.Client``). A task
    whose worker dies is rescheduled by the scheduler on another worker (how often is the
    scheduler's ``distributed.scheduler.allowed-failures``, default 3, read into
    ``allowed_failures``); ``retries`` re-runs tasks that raise (``execute`` never does for a bad
    input). Each attempt announces its worker as an event, so a row's ``attempts`` and
    ``workers`` say where every attempt ran."""

    name = "dask"

    def __init__(self, cluster, retries: int = 2):
        self.cluster = cluster
        self.retries = retries
        self.allowed_failures = None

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
        topic = f"rigkit-batch-{uuid.uuid4().hex}"
        tried: dict[int, list] = collections.defaultdict(list)
        # Called on the client's event loop; every attempt's event reaches it before the result.
        client.subscribe_topic(topic, lambda event: tried[event[1]["index"]].append(event[1]["process"]))
        try:
            self.allowed_failures = client.run_on_scheduler(_allowed_failures)
            keys = [f"rigkit-batch-{t['index']}-{t['key'][:16]}" for t in tasks]
            futures = client.map(_dask_execute, tasks, [topic] * len(tasks), key=keys, pure=False,
                                 retries=self.retries)
            by_key = dict(zip(keys, tasks))
            for fut in as_completed(futures):
                task = by_key[fut.key]
                try:
                    row = _tried(fut.result(), tried.pop(task["index"], []))
                except Exception as e:  # KilledWorker and the like: the task itself never raises
                    workers = tried.pop(task["index"], [])
                    row = _lost(task, max(len(workers), 1), f"{type(e).__name__}: {e}", workers)
                fut.release()
                yield row
        finally:
            client.unsubscribe_topic(topic)
            if own:
                client.close()


def _allowed_failures(dask_scheduler=None):
    return dask_scheduler.allowed_failures


_RAY_NAMESPACE = "rigkit-batch"


def _ray_record(run: str, index: int, worker: str) -> None:
    """Puts ``worker`` as an attempt of task ``index`` in Ray's key-value store (the GCS, up
    whenever the cluster is): key ``RUN/INDEX/NANOSECONDS``."""
    try:
        from ray.experimental.internal_kv import _internal_kv_put

        _internal_kv_put(f"{run}/{index}/{time.time_ns():020d}", worker, namespace=_RAY_NAMESPACE)
    except Exception:  # noqa: BLE001 - a record lost costs a name in `workers`, never the task
        pass


def _ray_workers(run: str, index: int) -> list:
    """Every recorded attempt's worker of task ``index``, in time order (empty when unknown)."""
    try:
        from ray.experimental.internal_kv import _internal_kv_get, _internal_kv_list

        keys = sorted(_internal_kv_list(f"{run}/{index}/", namespace=_RAY_NAMESPACE))
        return [_internal_kv_get(k, namespace=_RAY_NAMESPACE).decode() for k in keys]
    except Exception:  # noqa: BLE001 - Ray Client has no key-value store access
        return []


def _ray_execute(task: dict, run: str, character: bytes | None = None) -> dict:
    """A Ray task: records this attempt's worker (in a thread, beside the work, so it costs the
    task no round trip), runs it, and returns the row with Ray's attempt number."""
    me = worker_id()
    record = threading.Thread(target=_ray_record, args=(run, task["index"], me), daemon=True)
    record.start()
    row = execute(task, character)
    record.join()
    try:  # Ray's own count of this task's attempts so far (0 the first time)
        import ray._private.worker

        attempt = ray._private.worker.global_worker.core_worker.get_current_task_attempt_number()
    except Exception:  # noqa: BLE001 - an older or newer Ray without it
        attempt = 0
    row["attempts"], row["workers"] = attempt + 1, me
    return row


class RayExecutor:
    """A Ray cluster: ``auto`` (the one ``ray start`` runs here, or RAY_ADDRESS), ``ray://HOST:PORT``
    (Ray Client) or ``ray:HOST:PORT`` (a head's GCS address). Each task is a remote function
    with ``max_retries=retries``: a worker that dies mid-task has its task run again by another
    worker process. Each attempt records its worker in Ray's key-value store beside the work;
    a row whose task ran more than once (Ray's attempt number) gets the earlier workers from it."""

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
            remote = ray.remote(num_cpus=1, max_retries=self.retries)(_ray_execute)
            run = uuid.uuid4().hex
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
                ref = remote.remote(t, run, characters[onto]) if onto else remote.remote(t, run)
                refs[ref] = t
            while refs:
                done, _ = ray.wait(list(refs), num_returns=min(len(refs), 32), timeout=0.2)
                for ref in done:
                    task = refs.pop(ref)
                    try:
                        row = ray.get(ref)
                        if row["attempts"] > 1:  # retried: where did the earlier attempts run
                            earlier = [w for w in _ray_workers(run, task["index"]) if w != row["worker"]]
                            row["workers"] = ";".join(earlier + [row["worker"]])
                    except Exception as e:  # the worker died more often than max_retries
                        workers = _ray_workers(run, task["index"])
                        row = _lost(task, max(len(workers), self.retries + 1), f"{type(e).__name__}: {e}", workers)
                    yield row
            try:
                from ray.experimental.internal_kv import _internal_kv_del

                _internal_kv_del(f"{run}/", del_by_prefix=True, namespace=_RAY_NAMESPACE)
            except Exception:  # noqa: BLE001
                pass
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
