"""Measures rigkit.batch (BENCHMARKS.md "Batch", docs/scale.md); run under the timing lock:

    flock /tmp/rigkit-timing.lock python crates/rigkit-python/tests/bench_batch.py --takes 200

On one generated corpus (convert + reduce + retarget onto two characters, per take), in one run:
- the anchor: the same tasks as plain in-process ``_rigkit.batch_task`` calls, one loop, no batch
  layer; the batch with 1 worker; overhead per task = (batch - anchor) / tasks;
- 2 workers against 1, and the host's ceiling: the anchor loop split over 2 independent
  processes against the whole loop in one (no batch layer at all);
- with ``--dask``/``--ray``: the same batch on a Dask LocalCluster / local Ray with 2 workers,
  per-task overhead against the 2-worker local run.
With ``--op bake|weights``: only that operation (bake: every take at 30 fps to GLB; weights: copies
of CesiumMan and RiggedFigure rebound by bone distance), anchor and 1-worker batch in the same run,
overhead per task without the fixed cost. Prints a JSON record (and writes it to --json).
"""

import argparse
import json
import multiprocessing
import os
import pathlib
import shutil
import sys
import tempfile
import time

import rigkit.batch
from rigkit import _rigkit
from rigkit.batch import corpus

ROOT = pathlib.Path(__file__).resolve().parents[3]
DATA = pathlib.Path(os.environ.get("RIGKIT_DATA", ROOT.parent / "shared" / "data"))


def manifest(takes, out):
    return {
        "inputs": [str(takes / "*.bvh")], "out": str(out),
        "options": {"bvh_scale": 0.056444},
        "operations": [
            {"op": "convert", "to": "glb"},
            {"op": "reduce", "tolerance": 0.002, "to": "glb"},
            {"op": "retarget", "onto": [str(DATA / "gltf" / "CesiumMan.glb"), str(DATA / "gltf" / "RiggedFigure.glb")]},
        ],
    }


def op_manifest(op, takes, out, tmp):
    """The one-operation manifests of ``--op``."""
    if op == "bake":
        return {"inputs": [str(takes / "*.bvh")], "out": str(out),
                "operations": [{"op": "bake", "rate": 30, "bvh_scale": 0.056444}]}
    chars = tmp / "characters"
    if not chars.exists():
        chars.mkdir()
        for k in range(12):
            for c in ("CesiumMan.glb", "RiggedFigure.glb"):
                shutil.copy(DATA / "gltf" / c, chars / f"c{k:02d}_{c}")
    return {"inputs": [str(chars / "*.glb")], "out": str(out),
            "operations": [{"op": "weights", "method": "distance"}]}


def op_bench(op, takes, tmp, corrupt):
    """Anchor (plain calls) and the 1-worker batch of one operation, in the same run."""
    tasks = [t.as_dict() for t in rigkit.batch.plan(op_manifest(op, takes, tmp / "anchor", tmp)).tasks]
    n = len(tasks)
    direct(tasks[: min(10, n)])
    rec = {"operation": op, "tasks": n, "anchor_1_process_s": timed(direct, tasks)}
    s = rigkit.batch.run(op_manifest(op, takes, tmp / "w1", tmp), workers=1, progress=False)
    rec["batch_1_worker_s"] = s.seconds
    rec["ok"], rec["failed"] = s.ok, s.failed
    rec["plan_s"] = timed(rigkit.batch.plan, op_manifest(op, takes, tmp / "w1", tmp))
    t0 = time.perf_counter()
    row = next(iter(rigkit.batch.LocalExecutor(1).run(tasks[corrupt:corrupt + 1])))
    rec["worker_start_s"] = time.perf_counter() - t0 - row["call_seconds"]
    fixed = rec["plan_s"] + rec["worker_start_s"]
    rec["overhead_per_task_ms_incl_fixed"] = 1e3 * (s.seconds - rec["anchor_1_process_s"]) / n
    rec["overhead_per_task_ms"] = 1e3 * (s.seconds - fixed - rec["anchor_1_process_s"]) / n
    rec["worker_side_overhead_ms_mean"] = 1e3 * sum(float(r["seconds"]) - float(r["call_seconds"]) for r in s.rows) / n
    rec["call_ms_mean"] = 1e3 * sum(float(r["call_seconds"]) for r in s.rows) / n
    return rec


def direct(tasks):
    """The anchor: each task's rigkit call, nothing else (failures caught)."""
    for t in tasks:
        try:
            _rigkit.batch_task(t["operation"], t["input"], t["output"], t["options"])
        except Exception:
            pass


def _direct_child(tasks, barrier):
    direct(tasks[:2])  # imports and first calls before the clock starts
    barrier.wait()
    direct(tasks)


def timed(f, *a):
    t = time.perf_counter()
    f(*a)
    return time.perf_counter() - t


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--takes", type=int, default=200)
    p.add_argument("--corrupt", type=int, default=3)
    p.add_argument("--dask", action="store_true")
    p.add_argument("--ray", action="store_true")
    p.add_argument("--op", choices=("bake", "weights"))
    p.add_argument("--json")
    a = p.parse_args()
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="rigkit-bench-batch-"))
    try:
        takes = tmp / "takes"
        corpus.generate(DATA / "bvh", takes, a.takes, a.corrupt, seed=26)
        size = sum(f.stat().st_size for f in takes.glob("*.bvh"))
        if a.op:
            rec = op_bench(a.op, takes, tmp, a.corrupt if a.op == "bake" else 0)
            text = json.dumps(rec, indent=1)
            print(text)
            if a.json:
                pathlib.Path(a.json).write_text(text + "\n")
            return 0
        m = manifest(takes, tmp / "anchor")
        plan = rigkit.batch.plan(m)
        tasks = [t.as_dict() for t in plan.tasks]
        n = len(tasks)
        rec = {"takes": a.takes, "corrupt": a.corrupt, "tasks": n, "corpus_bytes": size,
               "cores": rigkit.batch.default_workers()}
        # Warm the page cache and the characters once (not timed).
        direct(tasks[: min(20, n)])
        rec["anchor_1_process_s"] = timed(direct, tasks)
        ctx = multiprocessing.get_context("spawn")

        barrier = ctx.Barrier(3)
        procs = [ctx.Process(target=_direct_child, args=(tasks[i::2], barrier)) for i in range(2)]
        for q in procs:
            q.start()
        barrier.wait()
        t0 = time.perf_counter()
        for q in procs:
            q.join()
        rec["anchor_2_processes_s"] = time.perf_counter() - t0
        rec["host_ceiling_2_vs_1"] = rec["anchor_1_process_s"] / rec["anchor_2_processes_s"]
        runs = {}
        for w in (1, 2):
            out = tmp / f"w{w}"
            s = rigkit.batch.run(manifest(takes, out), workers=w, progress=False)
            runs[w] = s
            rec[f"batch_{w}_worker_s"] = s.seconds
            assert s.failed == 4 * a.corrupt, (s.failed, s.errors[:3])
        rec["ok"], rec["failed"] = runs[1].ok, runs[1].failed
        # Fixed cost of a run: the plan (hashing inputs and the native module) and starting a worker.
        rec["plan_s"] = timed(rigkit.batch.plan, manifest(takes, tmp / "w1"))
        one = [t for t in tasks if t["operation"] == "convert"][5:6]
        t0 = time.perf_counter()
        row = next(iter(rigkit.batch.LocalExecutor(1).run(one)))
        rec["worker_start_s"] = time.perf_counter() - t0 - row["call_seconds"]
        rec["fixed_s"] = rec["plan_s"] + rec["worker_start_s"]
        rec["overhead_per_task_ms_incl_fixed"] = 1e3 * (rec["batch_1_worker_s"] - rec["anchor_1_process_s"]) / n
        rec["overhead_per_task_ms"] = 1e3 * (rec["batch_1_worker_s"] - rec["fixed_s"] - rec["anchor_1_process_s"]) / n
        worker_side = [float(r["seconds"]) - float(r["call_seconds"]) for r in runs[1].rows]
        rec["worker_side_overhead_ms_mean"] = 1e3 * sum(worker_side) / n
        call = sorted(float(r["call_seconds"]) for r in runs[1].rows)
        rec["call_ms_median"] = 1e3 * call[n // 2]
        by_op = {}
        for r in runs[1].rows:
            by_op.setdefault(r["operation"], []).append(float(r["call_seconds"]))
        rec["call_ms_mean_by_operation"] = {k: 1e3 * sum(v) / len(v) for k, v in by_op.items()}
        rec["batch_2_vs_1"] = rec["batch_1_worker_s"] / rec["batch_2_worker_s"]
        out_bytes = sum(f.stat().st_size for f in (tmp / "w1").rglob("*.glb"))
        rec["output_bytes"] = out_bytes
        if a.dask:
            import distributed

            with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                          dashboard_address=None, host="127.0.0.1") as c:
                s = rigkit.batch.run(manifest(takes, tmp / "dask"), cluster=c.scheduler_address, progress=False)
            rec["dask_2_workers_s"] = s.seconds
            rec["dask_overhead_per_task_ms_vs_local2"] = 1e3 * (s.seconds - rec["batch_2_worker_s"]) / n
        if a.ray:
            import ray

            os.environ.setdefault("RAY_AUTH_MODE", "disabled")
            ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, logging_level="ERROR")
            try:
                s = rigkit.batch.run(manifest(takes, tmp / "ray"), cluster="auto", progress=False)
            finally:
                ray.shutdown()
            rec["ray_2_workers_s"] = s.seconds
            rec["ray_overhead_per_task_ms_vs_local2"] = 1e3 * (s.seconds - rec["batch_2_worker_s"]) / n
        # Whole real takes (the 10 CMU files): per-take and per-frame cost of the retarget call.
        full = []
        for f in sorted((DATA / "bvh").glob("*.bvh")):
            for c in ("CesiumMan.glb", "RiggedFigure.glb"):
                opts = json.dumps({"onto": str(DATA / "gltf" / c)})
                t = time.perf_counter()
                fig = json.loads(_rigkit.batch_task("retarget", str(f), str(tmp / "full.glb"), opts))
                full.append((time.perf_counter() - t, fig["frames"], f.stat().st_size, (tmp / "full.glb").stat().st_size))
        rec["full_takes_retarget"] = {
            "tasks": len(full),
            "mean_s": sum(x[0] for x in full) / len(full),
            "mean_frames": sum(x[1] for x in full) / len(full),
            "us_per_frame": 1e6 * sum(x[0] for x in full) / sum(x[1] for x in full),
            "mean_input_bytes": sum(x[2] for x in full) / len(full),
            "mean_output_bytes": sum(x[3] for x in full) / len(full),
        }
        text = json.dumps(rec, indent=1)
        print(text)
        if a.json:
            pathlib.Path(a.json).write_text(text + "\n")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
