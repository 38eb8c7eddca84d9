"""rigkit.batch (issue 26, docs/batch.md): the local executor on a generated corpus with corrupt
takes, resume after a killed run, a killed worker, Dask and Ray giving the same bytes, the CLI
front. Outputs are checked against the single-file commands (`rigkit convert`, `rigkit retarget`)."""

import csv
import json
import os
import pathlib
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import rigkit
import rigkit.batch
from rigkit.batch import corpus

from conftest import data_dir

if os.environ.get("RIGKIT_TEST_BATCH") != "1":
    pytest.skip("SKIP: rigkit.batch tests run by `make test-batch` (it installs the [dask,ray] extras)",
                allow_module_level=True)

TAKES = 30
CORRUPT = 3
CHARACTERS = ("CesiumMan.glb", "RiggedFigure.glb")


def manifest(tmp, takes, out, **extra):
    d = data_dir()
    m = {
        "inputs": [str(takes / "*.bvh")],
        "out": str(out),
        "operations": [
            {"op": "convert", "to": "glb", "bvh_scale": 0.056444},
            {"op": "reduce", "tolerance": 0.002, "to": "glb", "bvh_scale": 0.056444},
            {"op": "retarget", "onto": [str(d / "gltf" / c) for c in CHARACTERS]},
            {"op": "info"},
        ],
    }
    m.update(extra)
    path = tmp / f"{out.name}.json"
    path.write_text(json.dumps(m))
    return path


def outputs(out):
    """Every output file under `out` (relative path -> bytes), tables and temporaries excluded."""
    files = {}
    for p in sorted(pathlib.Path(out).rglob("*")):
        if p.is_file() and p.suffix in (".glb", ".bvh", ".gltf"):
            assert not p.name.startswith("."), f"temporary file left: {p}"
            files[str(p.relative_to(out))] = p.read_bytes()
    return files


def rows(csv_path):
    with open(csv_path, newline="") as f:
        return list(csv.DictReader(f))


def cli(rigkit_cli, *args, **kw):
    env = dict(kw.pop("env", os.environ), RIGKIT_PYTHON=sys.executable)
    return subprocess.run([str(rigkit_cli), "batch", *map(str, args)], env=env, capture_output=True,
                          text=True, timeout=kw.pop("timeout", 300), **kw)


@pytest.fixture(scope="module")
def takes(tmp_path_factory):
    d = tmp_path_factory.mktemp("corpus")
    corpus.generate(data_dir() / "bvh", d, TAKES, CORRUPT, seed=26)
    return d


@pytest.fixture(scope="module")
def reference(takes, tmp_path_factory, rigkit_cli):
    """The local executor's run (2 workers) through the CLI: exit status, stderr, rows, outputs."""
    tmp = tmp_path_factory.mktemp("reference")
    out = tmp / "local"
    m = manifest(tmp, takes, out)
    r = cli(rigkit_cli, m, "--workers", 2)
    return {"run": r, "manifest": m, "out": out, "rows": rows(out / "results.csv"), "files": outputs(out)}


# The figures each operation's row must carry (docs/batch.md's table).
FIGURES_OF = {
    "convert": ("frames", "joints", "clips", "duration"),
    "reduce": ("frames", "joints", "keys_before", "keys_after", "max_error"),
    "retarget": ("frames", "scale", "mapped", "unmapped", "upright", "foot_error"),
    "bake": ("frames", "duration", "joints"),
    "bake_pc2": ("frames", "points", "method"),
    "weights": ("meshes", "vertices"),
    "motion_db": ("inputs", "frames", "joints", "clips", "duration"),
    "info": ("joints", "clips", "frames", "duration", "keys", "meshes"),
}


def assert_figures(csv_path):
    """Every ok row of the table carries its operation's figures, and the Parquet table beside
    it holds the same rows with the same values (typed). Returns the rows."""
    import pyarrow.parquet as pq

    got = rows(csv_path)
    assert got
    for r in got:
        assert r["workers"] and r["attempts"], r
        if r["status"] != "ok":
            continue
        op = "bake_pc2" if r["operation"] == "bake" and r["output"].endswith(".pc2") else r["operation"]
        missing = [k for k in FIGURES_OF[op] if r[k] == ""]
        assert not missing, (op, missing, r)
    table = pq.read_table(pathlib.Path(csv_path).with_suffix(".parquet")).to_pylist()
    assert len(table) == len(got)
    for r, t in zip(got, table):
        assert set(t) == set(r)
        for k, v in t.items():
            if v is None:
                assert r[k] == "", (k, r[k])
            elif isinstance(v, float):
                assert abs(v - float(r[k])) <= 1e-5 * max(1.0, abs(v)), (k, v, r[k])
            else:
                assert str(v) == r[k], (k, v, r[k])
    return got


def corrupt_names(takes):
    listed = json.loads((takes / "corpus.json").read_text())["takes"]
    return sorted(t["file"] for t in listed if t["corrupt"])


def test_corpus_is_reproducible_and_its_variants_are_what_they_say(tmp_path):
    src = data_dir() / "bvh"
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    corpus.generate(src, a, 12, 4, seed=5)
    corpus.generate(src, b, 12, 4, seed=5)
    corpus.generate(src, c, 12, 4, seed=6)
    names = sorted(p.name for p in a.glob("*.bvh"))
    assert names == sorted(p.name for p in b.glob("*.bvh"))
    assert all((a / n).read_bytes() == (b / n).read_bytes() for n in names)
    assert any((a / n).read_bytes() != (c / n).read_bytes() for n in names)
    for n in names:  # the corrupt ones, and only those, are refused by the loader
        if "_corrupt" in n:
            with pytest.raises((rigkit.RigkitError, ValueError, OSError)):
                rigkit.load(str(a / n))
        else:
            rigkit.load(str(a / n))
    # Re-ordered channels hold the same rotations: FK of both files agrees (independent of the
    # generator's own round-trip check: rigkit's BVH reader composes the listed order).
    original = corpus.Bvh((src / "cmu_09_01_run.bvh").read_text(), "run")
    original.data = original.data[:60]
    reordered = corpus.Bvh(original.text(), "copy")
    corpus._reorder(reordered, np.random.default_rng(1))
    mirrored = corpus.Bvh(original.text(), "copy")
    corpus._mirror(mirrored)
    (tmp_path / "o.bvh").write_text(original.text())
    (tmp_path / "r.bvh").write_text(reordered.text())
    (tmp_path / "m.bvh").write_text(mirrored.text())
    assert reordered.lines != original.lines
    o, r, m = (rigkit.load(str(tmp_path / f)) for f in ("o.bvh", "r.bvh", "m.bvh"))
    for t in (0.0, 0.2, 0.4):
        fo = o.skeleton.fk(o.clips[0].sample(t))[:, :3, 3]
        fr = r.skeleton.fk(r.clips[0].sample(t))[:, :3, 3]
        np.testing.assert_allclose(fr, fo, atol=2e-3)  # 4 decimals in the file, inches
        fm = m.skeleton.fk(m.clips[0].sample(t))[:, :3, 3]
        np.testing.assert_allclose(np.sort(fm[:, 0]), np.sort(-fo[:, 0]), atol=2e-3)  # reflected in x


def test_local_batch_reports_exactly_the_corrupt_takes_and_exits_1(reference, takes):
    r = reference["run"]
    assert r.returncode == 1, r.stderr
    bad = corrupt_names(takes)
    failed = [row for row in reference["rows"] if row["status"] == "failed"]
    ops = 1 + 1 + len(CHARACTERS) + 1  # convert, reduce, retarget x2, info
    assert len(reference["rows"]) == TAKES * ops
    assert sorted({pathlib.Path(row["input"]).name for row in failed}) == bad
    assert len(failed) == CORRUPT * ops
    for row in failed:  # FILE: ELEMENT: problem, printed as it arrived
        assert row["error"].startswith(row["input"] + ": "), row["error"]
        assert f"rigkit: {row['error']}" in r.stderr
    assert "rigkit batch: " in r.stderr and f"{len(failed)} failed" in r.stderr
    # The progress line (stderr is not a terminal: plain lines, at most one a second, and the
    # last at the end): count, share, rate, ETA, failures; then the summary.
    import re
    total = TAKES * ops
    progress = re.findall(r"^rigkit batch: (\d+)/(\d+) \((\d+)%\), ([\d.]+)/s, ETA (\d+) s, (\d+) failed$",
                          r.stderr, re.M)
    assert progress and progress[-1][:3] == (str(total), str(total), "100") and progress[-1][5] == str(len(failed))
    assert all(int(n) == total for _, n, *_ in progress) and float(progress[-1][3]) > 0
    assert re.search(rf"^rigkit batch: {total} tasks in [\d.]+ s \([\d.]+/s, local\): {total - len(failed)} ok, "
                     rf"{len(failed)} failed, 0 unchanged \(skipped\); results .*results\.csv$", r.stderr, re.M), r.stderr[-500:]
    ok = [row for row in reference["rows"] if row["status"] == "ok"]
    assert len(ok) == (TAKES - CORRUPT) * ops
    reduce_rows = [row for row in ok if row["operation"] == "reduce"]
    assert all(int(row["keys_after"]) < int(row["keys_before"]) for row in reduce_rows)
    assert all(float(row["max_error"]) <= 0.002 * 1.0001 for row in reduce_rows)
    assert all(int(row["frames"]) > 0 for row in ok)
    assert len(reference["files"]) == (TAKES - CORRUPT) * (ops - 1)  # info writes nothing
    # Every row's figures, in the CSV and the Parquet beside it.
    assert_figures(reference["out"] / "results.csv")
    for row in ok:
        if row["operation"] == "retarget":  # upright, the feet on the ground to 1 cm
            assert row["upright"] == "1" and float(row["foot_error"]) < 0.01, row
            assert int(row["mapped"]) >= 10 and float(row["scale"]) > 0


def test_progress_is_a_tqdm_bar_in_jupyter_and_on_a_terminal(monkeypatch):
    """In a Jupyter kernel (ipykernel imported) or on a terminal the progress is a tqdm.auto bar
    counting tasks with the failures beside it; failures are written above it."""
    import io
    import types

    from rigkit.batch.results import Progress

    pytest.importorskip("tqdm", reason="SKIP: tqdm not installed (the [batch] extra)")
    monkeypatch.setitem(sys.modules, "ipykernel", types.ModuleType("ipykernel"))
    stream = io.StringIO()
    bar = Progress(3, stream=stream)
    assert bar.bar is not None and type(bar.bar).__module__.startswith("tqdm")
    bar.update(False)
    bar.failure("a.bvh: line 3: bad")
    bar.update(True)
    bar.update(False)
    bar.close()
    text = stream.getvalue()
    assert "rigkit: a.bvh: line 3: bad" in text and "3/3" in text and "failed=1" in text, text


def test_a_toml_manifest_is_the_json_one(takes, tmp_path):
    """The same manifest written in TOML gives the same rows as in JSON."""
    names = sorted(p.name for p in takes.glob("*.bvh"))[2:5]  # one corrupt take and two good ones
    inputs = ", ".join(f'"{takes / n}"' for n in names)
    (tmp_path / "m.toml").write_text(f"""inputs = [{inputs}]
out = "toml_out"
retries = 1

[options]
bvh_scale = 0.056444

[[operations]]
op = "info"

[[operations]]
op = "convert"
to = "bvh"
name = "{{stem}}_converted.{{ext}}"
""")
    data = {"inputs": [str(takes / n) for n in names], "out": "json_out", "retries": 1,
            "options": {"bvh_scale": 0.056444},
            "operations": [{"op": "info"}, {"op": "convert", "to": "bvh", "name": "{stem}_converted.{ext}"}]}
    (tmp_path / "m.json").write_text(json.dumps(data))
    a = rigkit.batch.run(tmp_path / "m.toml", workers=1, progress=False)
    b = rigkit.batch.run(tmp_path / "m.json", workers=1, progress=False)
    assert (a.ok, a.failed) == (b.ok, b.failed) == (4, 2)
    keep = ("operation", "status", "frames", "joints", "keys", "error")
    assert sorted(tuple(r[k] for k in keep) for r in a.rows) == sorted(tuple(r[k] for k in keep) for r in b.rows)
    assert outputs(tmp_path / "toml_out") == outputs(tmp_path / "json_out") != {}


def test_batch_outputs_are_the_single_file_commands_bytes(reference, takes, rigkit_cli, tmp_path):
    d = data_dir()
    name = sorted(p.name for p in takes.glob("*.bvh") if "_corrupt" not in p.name)[5]
    stem = name[:-4]
    subprocess.run([rigkit_cli, "convert", takes / name, tmp_path / "c.glb", "--scale", "0.056444"],
                   check=True, capture_output=True)
    assert (tmp_path / "c.glb").read_bytes() == reference["files"][f"convert/{stem}.glb"]
    subprocess.run([rigkit_cli, "retarget", "--motion", takes / name, "--onto", d / "gltf" / CHARACTERS[0],
                    "--out", tmp_path / "r.glb"], check=True, capture_output=True)
    assert (tmp_path / "r.glb").read_bytes() == reference["files"][f"retarget/CesiumMan/{stem}.glb"]


def test_resume_after_a_killed_run_redoes_only_what_is_unfinished_or_failed(reference, takes, rigkit_cli, tmp_path):
    out = tmp_path / "killed"
    m = manifest(tmp_path, takes, out)
    env = dict(os.environ, RIGKIT_PYTHON=sys.executable)
    p = subprocess.Popen([str(rigkit_cli), "batch", str(m), "--workers", "2", "--quiet"], env=env,
                         start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    total = len(reference["rows"])
    deadline = time.time() + 120
    while time.time() < deadline:
        path = out / "results.csv"
        if path.exists() and len(path.read_text().splitlines()) > total // 3:
            break
        time.sleep(0.05)
    os.killpg(p.pid, signal.SIGKILL)  # the driver and its workers, mid-run
    p.wait()
    before = rows(out / "results.csv")
    done_ok = sum(1 for row in before if row["status"] == "ok")
    assert 0 < len(before) < total, "the kill did not land mid-run"
    r = cli(rigkit_cli, m, "--workers", 2, "--resume")
    assert r.returncode == 1  # the corrupt takes fail again
    after = rows(out / "results.csv")
    assert len(after) == total
    cached = [row for row in after if row["status"] == "cached"]
    assert len(cached) == done_ok  # every finished ok task skipped, nothing else
    redone = total - len(cached)
    assert f"{len(cached)} unchanged (skipped)" in r.stderr
    assert redone == total - done_ok
    assert outputs(out) == reference["files"]
    # A second resume does nothing but the failed ones.
    r = cli(rigkit_cli, m, "--workers", 2, "--resume")
    again = rows(out / "results.csv")
    assert sum(1 for row in again if row["status"] == "cached") == total - CORRUPT * 5
    assert sum(1 for row in again if row["status"] == "failed") == CORRUPT * 5
    # Changing an option changes the keys: reduce runs again, the rest stays.
    data = json.loads(m.read_text())
    data["operations"][1]["tolerance"] = 0.003
    m.write_text(json.dumps(data))
    cli(rigkit_cli, m, "--workers", 2, "--resume")
    third = rows(out / "results.csv")
    assert {row["operation"] for row in third if row["status"] == "ok"} == {"reduce"}


class Killer:
    """Kills every worker that announces it holds a task (RIGKIT_BATCH_HOLD, rigkit.batch.task.
    hold_if_asked): SIGKILL of the host:pid written in DIR/held-INDEX-ATTEMPT, from this test,
    while the worker is inside the task. `killed`: (index, attempt, "host:pid") in order."""

    def __init__(self, folder):
        self.folder = pathlib.Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.killed, self.done = [], threading.Event()
        self.thread = threading.Thread(target=self._run)

    def env(self, pattern):
        return f"{self.folder}:{pattern}"

    def _run(self):
        seen = set()
        while not self.done.is_set():
            for p in sorted(self.folder.glob("held-*")):
                text = p.read_text() if p.name not in seen else ""
                if not text.endswith("\n"):
                    continue  # not yet whole
                seen.add(p.name)
                worker = text.strip()
                os.kill(int(worker.rsplit(":", 1)[1]), signal.SIGKILL)
                _, index, attempt = p.name.split("-")
                self.killed.append((int(index), int(attempt), worker))
            time.sleep(0.01)

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.done.set()
        self.thread.join()


def _retried_elsewhere(rows_, killer, pattern):
    """The held task's row: ok on its second attempt, in another worker process than the one
    killed holding it; every other row one attempt. Returns the row."""
    assert len(killer.killed) == 1, killer.killed
    held = [r for r in rows_ if pattern in f"{r['input']} {r['operation']} {r['character']}"]
    assert len(held) == 1, held
    row = held[0]
    killed = killer.killed[0][2]
    assert row["status"] == "ok", row
    assert int(row["attempts"]) == 2
    assert row["workers"].split(";") == [killed, row["worker"]] and row["worker"] != killed, row
    for r in rows_:
        if r is not row and r["worker"]:  # one attempt, or a result lost with the killed worker
            tried = r["workers"].split(";")
            assert tried[-1] == r["worker"] and (len(tried) == 1 or tried[:-1] == [killed]), r
    return row


def _held_pattern(sub, operation, character=""):
    """A good take's task in the middle of the run: 'NAME OPERATION CHARACTER' to hold."""
    good = sorted(p.name for p in sub.glob("*.bvh") if "_corrupt" not in p.name)
    return f"{good[len(good) // 2]} {operation} {character}".rstrip()


def test_a_killed_worker_is_replaced_and_its_task_runs_again_elsewhere(reference, takes, rigkit_cli, tmp_path):
    """The local executor through `rigkit batch`: the worker holding one retarget task is
    SIGKILLed by the test mid-task; the driver starts another, the task runs again there (the
    row: attempts 2, workers KILLED;OTHER) and every task appears once with the same bytes."""
    out = tmp_path / "lost"
    m = manifest(tmp_path, takes, out)
    pattern = _held_pattern(takes, "retarget", "CesiumMan")
    with Killer(tmp_path / "held") as killer:
        env = dict(os.environ, RIGKIT_PYTHON=sys.executable, RIGKIT_BATCH_HOLD=killer.env(pattern))
        r = subprocess.run([str(rigkit_cli), "batch", str(m), "--workers", "2", "--quiet"], env=env,
                           capture_output=True, text=True, timeout=300)
    assert r.returncode == 1, r.stderr  # the corrupt takes
    after = rows(out / "results.csv")
    keys = [(row["input"], row["operation"], row["character"]) for row in after]
    assert len(keys) == len(set(keys)) == len(reference["rows"])  # each task exactly once
    assert all(row["status"] == "ok" or "_corrupt" in row["input"] for row in after)
    _retried_elsewhere(after, killer, pattern)
    assert outputs(out) == reference["files"]


def test_a_task_whose_worker_always_dies_is_reported_after_the_retry_limit(takes, tmp_path, monkeypatch):
    """Every attempt of one task killed: with retries 1 it runs twice (two workers named) and is
    reported failed, 'worker lost 2 times'; the batch goes on."""
    name = sorted(p.name for p in takes.glob("*.bvh") if "_corrupt" not in p.name)[0]
    m = {"inputs": [str(takes / name)], "out": str(tmp_path / "out"), "retries": 1,
         "operations": [{"op": "convert", "to": "bvh"}, {"op": "info"}]}
    with Killer(tmp_path / "held") as killer:
        monkeypatch.setenv("RIGKIT_BATCH_HOLD", killer.env(f"*{name} info"))
        s = rigkit.batch.run(m, workers=1, progress=False)
    assert (s.ok, s.failed) == (1, 1)
    row = next(r for r in s.rows if r["operation"] == "info")
    assert row["status"] == "failed" and "worker lost 2 times" in row["error"], row
    assert int(row["attempts"]) == 2 and row["workers"].split(";") == [k[2] for k in killer.killed]
    assert len(set(row["workers"].split(";"))) == 2


def _subset(takes, tmp, n=8):
    d = tmp / "subset"
    d.mkdir()
    for p in sorted(takes.glob("*.bvh"))[:n]:
        shutil.copy(p, d / p.name)
    return d


def _each_task_once(rows_, sub):
    keys = [(row["input"], row["operation"], row["character"]) for row in rows_]
    assert len(keys) == len(set(keys)) == len(list(sub.glob("*.bvh"))) * 5


def _reference_of(reference, sub):
    names = {p.name for p in sub.glob("*.bvh")}
    return {k: v for k, v in reference["files"].items() if k.rsplit("/", 1)[-1][:-4] + ".bvh" in names}


def test_dask_local_cluster_retries_a_lost_task_elsewhere_with_the_local_bytes(reference, takes, rigkit_cli, tmp_path, monkeypatch):
    """`rigkit batch M --cluster tcp://...` on a Dask LocalCluster (2 worker processes): the worker holding one reduce task is SIGKILLed
    mid-task; the scheduler runs the task again on another worker process (its row: attempts 2,
    workers KILLED;OTHER, from the attempts' events), every task once, the local executor's bytes."""
    distributed = pytest.importorskip("distributed", reason="SKIP: dask.distributed not installed (pip install './crates/rigkit-python[dask]')")
    sub = _subset(takes, tmp_path)
    out = tmp_path / "dask"
    m = manifest(tmp_path, sub, out)
    pattern = _held_pattern(sub, "reduce")
    with Killer(tmp_path / "held") as killer:
        monkeypatch.setenv("RIGKIT_BATCH_HOLD", killer.env(pattern))  # the workers' environment
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                      dashboard_address=None, host="127.0.0.1") as cluster:
            # The command line front: rigkit batch MANIFEST --cluster tcp://HOST:PORT.
            r = cli(rigkit_cli, m, "--cluster", cluster.scheduler_address)
    assert r.returncode == 1, r.stderr  # the corrupt takes
    good = (len(list(sub.glob("*.bvh"))) - CORRUPT) * 5
    assert f"dask): {good} ok, {CORRUPT * 5} failed" in r.stderr, r.stderr[-400:]
    table = rows(out / "results.csv")
    _each_task_once(table, sub)
    _retried_elsewhere(table, killer, pattern)
    got = outputs(out)
    assert got and got == _reference_of(reference, sub)
    assert len({row["worker"] for row in table if row["worker"]}) >= 2


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_ray_local_head_retries_a_lost_task_elsewhere_with_the_local_bytes(reference, takes, rigkit_cli, tmp_path, monkeypatch):
    """A Ray head started here (`ray start --head` on 127.0.0.1, 2 CPUs; with RIGKIT_TEST_RAY_NODES=2
    a head of 0 CPUs and two `ray start --address` worker nodes of 1 CPU; `ray stop` after): the
    worker process holding one retarget task is SIGKILLed mid-task; Ray runs it again (max_retries)
    in another worker process (its row: attempts 2, workers KILLED;OTHER, from Ray's attempt
    number and key-value store), every task once, the characters put in the object store once each, the local bytes."""
    pytest.importorskip("ray", reason="SKIP: ray not installed (pip install './crates/rigkit-python[ray]')")
    ray_bin = pathlib.Path(sys.executable).parent / "ray"
    sub = _subset(takes, tmp_path)
    out = tmp_path / "ray"
    m = manifest(tmp_path, sub, out)
    pattern = _held_pattern(sub, "retarget", "RiggedFigure")
    port = _free_port()
    killer = Killer(tmp_path / "held")
    # A 127.0.0.1-only cluster without token authentication, whatever ~/.ray/auth_token holds
    # (its presence turns token auth on for `ray start` when RAY_AUTH_MODE is unset).
    monkeypatch.setenv("RAY_AUTH_MODE", "disabled")
    env = dict(os.environ, RAY_USAGE_STATS_ENABLED="0", RAY_AUTH_MODE="disabled",
               RIGKIT_BATCH_HOLD=killer.env(pattern))  # the workers' environment
    client_port = _free_port()
    # By default one head node with 2 CPUs (two worker processes). RIGKIT_TEST_RAY_NODES=2: a head
    # that runs no tasks and two worker nodes of 1 CPU each (105 s instead of 45 s at load 14).
    nodes = int(os.environ.get("RIGKIT_TEST_RAY_NODES", "0"))
    start = subprocess.run([str(ray_bin), "start", "--head", "--node-ip-address", "127.0.0.1",
                            "--port", str(port), "--num-cpus", "0" if nodes else "2", "--include-dashboard", "false",
                            "--ray-client-server-port", str(client_port),
                            "--disable-usage-stats"], env=env, capture_output=True, text=True, timeout=180)
    # Worker nodes one after the other (a raylet must register within Ray's fixed 30 s, which two
    # starting at once on a loaded 2-core host can miss), each tried twice.
    for _ in range(nodes if start.returncode == 0 else 0):
        for attempt in range(2):
            start = subprocess.run([str(ray_bin), "start", "--address", f"127.0.0.1:{port}", "--node-ip-address",
                                    "127.0.0.1", "--num-cpus", "1", "--disable-usage-stats"], env=env,
                                   capture_output=True, text=True, timeout=180)
            if start.returncode == 0:
                break
        if start.returncode != 0:
            break
    if start.returncode != 0:
        subprocess.run([str(ray_bin), "stop", "--force"], env=env, capture_output=True, timeout=120)
        msg = f"SKIP: ray start failed here: {start.stderr.strip().splitlines()[-1:]}"
        print(msg)
        if os.environ.get("CI") == "true":
            pytest.fail(msg)
        pytest.skip(msg)
    try:
        ex = rigkit.batch.RayExecutor(f"127.0.0.1:{port}")
        with killer:
            s = rigkit.batch.run(m, progress=False, executor=ex)
        # The command line's ways to name a Ray cluster, on one good take's info task: --cluster
        # auto (the cluster RAY_ADDRESS names) and --cluster ray://HOST:PORT (Ray Client).
        one = tmp_path / "one"
        one.mkdir()
        shutil.copy(sorted(sub.glob("*_original.bvh"))[-1], one)
        # Ray Client's server sometimes fails to start in time on the loaded host (1 run in 4):
        # opt in with RIGKIT_TEST_RAY_CLIENT=1.
        clusters = [("auto", "auto")]
        if os.environ.get("RIGKIT_TEST_RAY_CLIENT") == "1":
            clusters.append(("client", f"ray://127.0.0.1:{client_port}"))
        fronts = {}
        for name, cluster in clusters:
            mm = tmp_path / f"{name}.json"
            mm.write_text(json.dumps({"inputs": [str(one / "*.bvh")], "out": str(tmp_path / name),
                                      "operations": [{"op": "info"}]}))
            fronts[name] = subprocess.Popen(  # both at once: most of each is waiting on start-ups
                [str(rigkit_cli), "batch", str(mm), "--cluster", cluster], stdout=subprocess.DEVNULL,
                stderr=subprocess.PIPE, text=True,
                env=dict(env, RIGKIT_PYTHON=sys.executable, RAY_ADDRESS=f"127.0.0.1:{port}"))
        for name, p in fronts.items():
            err = p.communicate(timeout=300)[1]
            fronts[name] = subprocess.CompletedProcess(p.args, p.returncode, "", err)
    finally:
        subprocess.run([str(ray_bin), "stop", "--force"], env=env, capture_output=True, timeout=120)
    _each_task_once(s.rows, sub)
    assert ex.characters_put == len(CHARACTERS)  # each character put in the object store once
    assert s.executor == "ray"
    assert s.failed == CORRUPT * 5
    _retried_elsewhere(rows(out / "results.csv"), killer, pattern)
    assert outputs(out) == _reference_of(reference, sub)
    for name, r in fronts.items():
        assert r.returncode == 0 and "ray): 1 ok, 0 failed" in r.stderr, (name, r.stderr[-600:])
        row = rows(tmp_path / name / "results.csv")[0]
        assert row["status"] == "ok" and int(row["joints"]) > 10, row


def test_batch_convert_form_and_refusals(takes, rigkit_cli, tmp_path):
    inputs = sorted(takes.glob("*.bvh"))[:6]
    r = cli(rigkit_cli, "convert", "--to", "bvh", "--out", tmp_path / "bvh", "--results", tmp_path / "r.csv",
            "--workers", 2, *inputs)
    assert r.returncode == 1  # the first three takes are corrupt
    got = rows(tmp_path / "r.csv")
    assert sorted(row["status"] for row in got) == ["failed"] * 3 + ["ok"] * 3
    assert sorted(p.name for p in (tmp_path / "bvh").iterdir()) == sorted(
        p.stem + ".bvh" for p in inputs if "_corrupt" not in p.name)
    r = cli(rigkit_cli, "convert", "--to", "bvh", "--out", tmp_path / "ok", *inputs[3:])
    assert r.returncode == 0, r.stderr
    # A wrong option refuses the manifest before any work, naming the option.
    m = manifest(tmp_path, takes, tmp_path / "wrong")
    data = json.loads(m.read_text())
    data["operations"][1]["tolerence"] = 0.1
    m.write_text(json.dumps(data))
    r = cli(rigkit_cli, m)
    assert r.returncode == 1 and "reduce option 'tolerence': unknown" in r.stderr
    assert not (tmp_path / "wrong").exists()
    data["operations"][1].pop("tolerence")
    data["inputs"] = [str(takes / "*.fbx")]
    m.write_text(json.dumps(data))
    r = cli(rigkit_cli, m)
    assert r.returncode == 1 and "matches no file" in r.stderr
    # Without the Python package the command says how to install it.
    env = dict(os.environ, RIGKIT_PYTHON=str(tmp_path / "no-python"))
    r = subprocess.run([str(rigkit_cli), "batch", str(m)], env=env, capture_output=True, text=True)
    assert r.returncode == 1 and "pip install ./crates/rigkit-python" in r.stderr
    assert r.stderr.startswith("rigkit: batch: ")


def test_bake_and_weights_are_the_single_file_commands_bytes(takes, rigkit_cli, tmp_path):
    d = data_dir()
    names = sorted(p.name for p in takes.glob("*.bvh") if "_corrupt" not in p.name)[:3]
    characters = [str(d / "gltf" / c) for c in CHARACTERS]
    m = {
        "inputs": [str(takes / n) for n in names],
        "out": str(tmp_path / "out"),
        "operations": [
            {"op": "bake", "rate": 24, "bvh_scale": 0.056444},
            {"op": "bake", "rate": 24, "to": "bvh", "name": "bake_bvh/{stem}.{ext}"},
        ],
    }
    s = rigkit.batch.run(m, workers=2, progress=False)
    assert s.failed == 0 and s.ok == 2 * len(names), s.errors
    files = outputs(tmp_path / "out")
    for n in names:
        stem = n[:-4]
        subprocess.run([rigkit_cli, "convert", takes / n, tmp_path / "b.glb", "--scale", "0.056444",
                        "--bake", "24"], check=True, capture_output=True)
        assert (tmp_path / "b.glb").read_bytes() == files[f"bake/{stem}.glb"]
        subprocess.run([rigkit_cli, "convert", takes / n, tmp_path / "b.bvh", "--bake", "24"], check=True,
                       capture_output=True)
        assert (tmp_path / "b.bvh").read_bytes() == files[f"bake_bvh/{stem}.bvh"]
    # The baked clip is the source sampled every 1/24 s (FK of both files, an independent check).
    src = rigkit.load(str(takes / names[0]), bvh_scale=0.056444)
    baked = rigkit.load(str(tmp_path / "out" / "bake" / (names[0][:-4] + ".glb")))
    sk, bk = src.skeleton, baked.skeleton
    order = [bk.names.index(n) for n in sk.names]
    # Frames 0, 1/24, ... up to the source's end: the baked clip ends at the last of them.
    last = int(src.clips[0].duration * 24 + 1e-3)
    assert abs(baked.clips[0].duration - last / 24) < 1e-5 and baked.clips[0].start == 0.0
    for k in (0, 7, 20):
        fo = sk.fk(src.clips[0].sample(src.clips[0].start + k / 24))[:, :3, 3]
        fb = bk.fk(baked.clips[0].sample(k / 24))[order, :3, 3]
        np.testing.assert_allclose(fb, fo, atol=1e-4)
    # Weights: the characters rebound by bone distance, as `rigkit weights` writes them.
    w = {"inputs": characters, "out": str(tmp_path / "w"),
         "operations": [{"op": "weights", "method": "distance", "max_influences": 4}]}
    s = rigkit.batch.run(w, workers=2, progress=False)
    assert s.failed == 0 and s.ok == len(characters), s.errors
    files = outputs(tmp_path / "w")
    for c in characters:
        subprocess.run([rigkit_cli, "weights", c, "--method", "distance", "--out", tmp_path / "w.glb"],
                       check=True, capture_output=True)
        assert (tmp_path / "w.glb").read_bytes() == files[f"weights/{pathlib.Path(c).stem}.glb"]
    assert_figures(tmp_path / "out" / "results.csv")
    for r in assert_figures(tmp_path / "w" / "results.csv"):
        # vertices: every skinned primitive's vertex count (the rebound ones), from the file.
        a = rigkit.load(r["input"])
        assert int(r["meshes"]) >= 1
        assert int(r["vertices"]) == sum(len(m.positions) for m in a.meshes if m.skin is not None), r


def test_bake_to_pc2_is_the_cli_point_cache_and_the_skinned_positions(rigkit_cli, tmp_path):
    """`bake` with `"to": "pc2"`: CesiumMan's skinned vertices every 1/24 s as a PC2 point cache,
    the bytes of `rigkit convert --bake 24 X.pc2`; its header fields, and frame k's positions are
    `rigkit skin --time k/24`'s (the CLI's skin path, JSON text) within 1e-6."""
    import struct
    man = data_dir() / "gltf" / "CesiumMan.glb"
    m = {"inputs": [str(man)], "out": str(tmp_path / "out"),
         "operations": [{"op": "bake", "rate": 24, "to": "pc2"}]}
    s = rigkit.batch.run(m, workers=1, progress=False)
    assert s.failed == 0 and s.ok == 1, s.errors
    got = (tmp_path / "out" / "bake" / "CesiumMan.pc2").read_bytes()
    subprocess.run([rigkit_cli, "convert", man, tmp_path / "c.pc2", "--bake", "24"], check=True,
                   capture_output=True)
    assert (tmp_path / "c.pc2").read_bytes() == got
    assert got[:12] == b"POINTCACHE2\0"
    version, points, start, rate, samples = struct.unpack("<iiffi", got[12:32])
    asset = rigkit.load(str(man))
    last = int(asset.clips[0].duration * 24 + 1e-3)
    assert (version, start, rate, samples) == (1, 0.0, 1.0, last + 1)
    assert len(got) == 32 + samples * points * 12
    cache = np.frombuffer(got, dtype="<f4", offset=32).reshape(samples, points, 3)
    for k in (0, 7, samples - 1):
        out = tmp_path / f"s{k}.json"
        subprocess.run([rigkit_cli, "skin", man, "--clip", "0", "--time", repr(k / 24), "--out", out],
                       check=True, capture_output=True)
        doc = json.loads(out.read_text())
        want = np.concatenate([np.array(mesh["positions"], dtype=np.float64) for mesh in doc["meshes"]])
        assert want.shape == (points, 3)
        np.testing.assert_allclose(cache[k], want, atol=1e-6, rtol=0)
    # The frames move (a cache of the rest pose would pass the byte checks).
    assert np.abs(cache[samples // 2] - cache[0]).max() > 1e-3
    # The skinning method is an option: dual quaternions and centres of rotation, each frame
    # `rigkit skin --method M`'s positions, and not LBS's (the methods differ on this rig).
    m["operations"] = [{"op": "bake", "rate": 24, "to": "pc2", "method": k, "name": "{op}/{stem}_" + k + ".{ext}"}
                       for k in ("dqs", "cor")]
    s = rigkit.batch.run(m, workers=1, progress=False)
    assert s.failed == 0 and s.ok == 2, s.errors
    table = assert_figures(tmp_path / "out" / "results.csv")
    assert sorted((r["method"], int(r["points"]), int(r["frames"])) for r in table) == [
        ("cor", points, samples), ("dqs", points, samples)]
    for method in ("dqs", "cor"):
        data = (tmp_path / "out" / "bake" / f"CesiumMan_{method}.pc2").read_bytes()
        assert data[:32] == got[:32]
        other = np.frombuffer(data, dtype="<f4", offset=32).reshape(samples, points, 3)
        for k in (7, samples - 1):
            out = tmp_path / f"{method}{k}.json"
            subprocess.run([rigkit_cli, "skin", man, "--clip", "0", "--time", repr(k / 24), "--method", method,
                            "--out", out], check=True, capture_output=True)
            doc = json.loads(out.read_text())
            want = np.concatenate([np.array(mesh["positions"], dtype=np.float64) for mesh in doc["meshes"]])
            np.testing.assert_allclose(other[k], want, atol=1e-6, rtol=0)
        assert np.abs(other[7] - cache[7]).max() > 1e-4, method  # not the LBS cache
    # A method on joint keys (no skinning) or an unknown one is refused before any work.
    for op in ({"op": "bake", "method": "dqs"}, {"op": "bake", "to": "pc2", "method": "slerp"}):
        with pytest.raises(Exception, match="method"):
            rigkit.batch.run({"inputs": [str(man)], "out": str(tmp_path / "bad"), "operations": [op]},
                             workers=1, progress=False)
    # A point cache is bake's alone, and a wrong extension is refused before any work.
    for op, to in (("convert", "pc2"), ("bake", "pc3")):
        with pytest.raises(Exception, match=r"\.?pc[23]|extension"):
            rigkit.batch.run({"inputs": [str(man)], "out": str(tmp_path / "bad"),
                              "operations": [{"op": op, "to": to}]}, workers=1, progress=False)


def test_motion_db_is_one_task_over_the_set_with_the_clis_bytes(takes, rigkit_cli, tmp_path):
    """`motion_db`: ONE database from every input (one task), the bytes of `rigkit motion db
    --clips` of the same files in the same order; a resume with the set unchanged skips it."""
    names = sorted(p.name for p in takes.glob("*.bvh") if "_corrupt" not in p.name)[:3]
    m = {"inputs": [str(takes / n) for n in names], "out": str(tmp_path / "out"),
         "operations": [{"op": "motion_db", "mirror": True, "rate": 30, "bvh_scale": 0.056444}]}
    s = rigkit.batch.run(m, workers=1, progress=False)
    assert s.failed == 0 and s.ok == 1, s.errors
    row = assert_figures(tmp_path / "out" / "results.csv")[0]
    assert int(row["inputs"]) == 3 and int(row["clips"]) >= 3, row
    got = (tmp_path / "out" / "motion_db.rkm").read_bytes()
    assert got[:8] == b"RIGKITMD"
    subprocess.run([rigkit_cli, "motion", "db", "--clips", *[takes / n for n in names], "--mirror",
                    "--rate", "30", "--scale", "0.056444", "--out", tmp_path / "c.rkm"],
                   check=True, capture_output=True)
    assert (tmp_path / "c.rkm").read_bytes() == got
    s = rigkit.batch.run(m, workers=1, progress=False, resume=True)
    assert s.ok == 0 and s.cached == 1 and s.failed == 0


def test_inputs_and_outputs_on_a_local_s3_server_give_the_local_bytes(reference, takes, tmp_path, monkeypatch):
    """fsspec against a real object store: moto's S3 server on 127.0.0.1 (started here), the
    manifest's inputs, a character and the outputs as s3:// URLs; the bytes are the local run's."""
    s3fs = pytest.importorskip("s3fs", reason="SKIP: s3fs not installed (pip install -r requirements-batch-test.txt)")
    server = pathlib.Path(sys.executable).parent / "moto_server"
    if not server.exists():
        msg = "SKIP: moto_server not installed (pip install -r requirements-batch-test.txt)"
        print(msg)
        if os.environ.get("CI") == "true":
            pytest.fail(msg)
        pytest.skip(msg)
    import fsspec

    port = _free_port()
    endpoint = f"http://127.0.0.1:{port}"
    proc = subprocess.Popen([str(server), "-H", "127.0.0.1", "-p", str(port)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    for k, v in {"AWS_ACCESS_KEY_ID": "testing", "AWS_SECRET_ACCESS_KEY": "testing",
                 "AWS_DEFAULT_REGION": "us-east-1", "FSSPEC_S3_ENDPOINT_URL": endpoint}.items():
        monkeypatch.setenv(k, v)  # the spawned workers read fsspec's configuration from these
    monkeypatch.setitem(fsspec.config.conf, "s3", {"endpoint_url": endpoint})
    try:
        deadline = time.time() + 30
        while True:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
                break
            except OSError:
                assert time.time() < deadline, "moto_server did not start"
                time.sleep(0.1)
        fs = s3fs.S3FileSystem(endpoint_url=endpoint, key="testing", secret="testing")
        fs.mkdir("rigkit")
        sub = sorted(takes.glob("*.bvh"))[2:6]  # one corrupt take and three good ones
        for p in sub:
            fs.put_file(str(p), f"rigkit/takes/{p.name}")
        character = data_dir() / "gltf" / CHARACTERS[0]
        fs.put_file(str(character), f"rigkit/characters/{character.name}")
        m = json.loads(manifest(tmp_path, takes, tmp_path / "unused").read_text())
        m["inputs"] = ["s3://rigkit/takes/*.bvh"]
        m["out"] = "s3://rigkit/out"
        m["results"] = str(tmp_path / "s3.csv")
        m["operations"][2]["onto"] = [f"s3://rigkit/characters/{character.name}", str(data_dir() / "gltf" / CHARACTERS[1])]
        s = rigkit.batch.run(m, workers=2, progress=False)
        assert s.failed == 5 and s.ok == 3 * 5, s.errors
        assert all(e.startswith("s3://rigkit/takes/") for e in s.errors), s.errors
        fs.invalidate_cache()
        got = {f[len("rigkit/out/"):]: fs.cat_file(f) for f in fs.find("rigkit/out")}
        names = {p.name for p in sub}
        want = {k: v for k, v in reference["files"].items() if k.rsplit("/", 1)[-1][:-4] + ".bvh" in names}
        assert got == want
        r = rigkit.batch.run(m, workers=2, progress=False, resume=True)  # resume sees the objects
        assert r.cached == 3 * 5 and r.failed == 5
    finally:
        proc.terminate()
        proc.wait(timeout=30)


def _serve(argv, port, what):
    """Starts a local server (argv) and waits until it accepts connections on 127.0.0.1:port."""
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 30
    while True:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
            return proc
        except OSError:
            if time.time() > deadline or proc.poll() is not None:
                proc.kill()
                pytest.fail(f"{what} did not start")
            time.sleep(0.1)


def test_inputs_and_outputs_on_gcs_and_file_urls_give_the_local_bytes(reference, takes, tmp_path, monkeypatch):
    """fsspec's other schemes the issue names. gs://: gcsfs against a local Google Cloud Storage
    emulator (gcp-storage-emulator on 127.0.0.1, started here, in memory) holding the inputs and
    a character, the outputs written there; file://: inputs, a character, the output folder and
    the results as file:// URLs. Both give the local run's bytes; a resume on gs:// finds them."""
    gcsfs = pytest.importorskip("gcsfs", reason="SKIP: gcsfs not installed (pip install -r requirements-batch-test.txt)")
    server = pathlib.Path(sys.executable).parent / "gcp-storage-emulator"
    if not server.exists():
        msg = "SKIP: gcp-storage-emulator not installed (pip install -r requirements-batch-test.txt)"
        print(msg)
        if os.environ.get("CI") == "true":
            pytest.fail(msg)
        pytest.skip(msg)
    import fsspec

    sub = sorted(takes.glob("*.bvh"))[2:5]  # one corrupt take and two good ones
    names = {p.name for p in sub}
    want = {k: v for k, v in reference["files"].items() if k.rsplit("/", 1)[-1][:-4] + ".bvh" in names}
    characters = [data_dir() / "gltf" / c for c in CHARACTERS]
    base = json.loads(reference["manifest"].read_text())

    # file:// everywhere a path goes.
    local = tmp_path / "takes"
    local.mkdir()
    for p in sub:
        shutil.copy(p, local / p.name)
    m = dict(base, inputs=[f"file://{local}/*.bvh"], out=f"file://{tmp_path / 'file_out'}",
             results=f"file://{tmp_path / 'file.csv'}")
    m["operations"][2]["onto"] = [f"file://{c}" for c in characters]
    s = rigkit.batch.run(m, workers=2, progress=False)
    assert (s.failed, s.ok) == (5, 2 * 5), s.errors
    assert outputs(tmp_path / "file_out") == want
    assert_figures(tmp_path / "file.csv")

    # gs:// on the emulator: the spawned workers find it through the environment.
    port = _free_port()
    for k, v in {"STORAGE_EMULATOR_HOST": f"http://127.0.0.1:{port}", "FSSPEC_GS_TOKEN": "anon",
                 "FSSPEC_GS_PROJECT": "rigkit"}.items():
        monkeypatch.setenv(k, v)
    monkeypatch.setitem(fsspec.config.conf, "gs", {"token": "anon", "project": "rigkit"})
    proc = _serve([str(server), "start", "--host", "127.0.0.1", "--port", str(port), "--in-memory"], port,
                  "gcp-storage-emulator")
    try:
        fs = gcsfs.GCSFileSystem(token="anon", project="rigkit")
        fs.mkdir("rigkit")
        for p in sub:
            fs.put_file(str(p), f"rigkit/takes/{p.name}")
        fs.put_file(str(characters[0]), f"rigkit/characters/{characters[0].name}")
        m = dict(base, inputs=["gs://rigkit/takes/*.bvh"], out="gs://rigkit/out", results=str(tmp_path / "gs.csv"))
        m["operations"][2]["onto"] = [f"gs://rigkit/characters/{characters[0].name}", str(characters[1])]
        s = rigkit.batch.run(m, workers=2, progress=False)
        assert (s.failed, s.ok) == (5, 2 * 5), s.errors
        assert all(e.startswith("gs://rigkit/takes/") for e in s.errors), s.errors
        fs.invalidate_cache()
        got = {f[len("rigkit/out/"):]: fs.cat_file(f) for f in fs.find("rigkit/out")}
        assert got == want
        assert_figures(tmp_path / "gs.csv")
        r = rigkit.batch.run(m, workers=2, progress=False, resume=True)  # resume sees the objects
        assert (r.cached, r.failed) == (2 * 5, 5)
    finally:
        proc.terminate()
        proc.wait(timeout=30)
