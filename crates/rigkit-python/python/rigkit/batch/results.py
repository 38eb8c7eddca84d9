"""The results table (CSV written row by row as results arrive; Parquet beside it at the end
when pyarrow is installed), the previous run's table for resume, and the progress line."""

from __future__ import annotations

import csv
import os
import pathlib
import sys
import time

COLUMNS = ["input", "operation", "character", "output", "status", "error", "seconds",
           "call_seconds", "attempts", "frames", "joints", "clips", "duration", "keys",
           "keys_before", "keys_after", "max_error", "scale", "mapped", "unmapped", "upright",
           "foot_error", "meshes", "vertices", "points", "method", "inputs", "worker", "workers", "key"]
NUMERIC = {"seconds", "call_seconds", "duration", "max_error", "scale", "foot_error"}
INTEGER = {"attempts", "frames", "joints", "clips", "keys", "keys_before", "keys_after", "mapped", "unmapped",
           "upright", "meshes", "vertices", "points", "inputs"}


def identity(row) -> tuple:
    """What a row is about: the same task in two runs has the same identity."""
    get = row.get if isinstance(row, dict) else (lambda k: getattr(row, "operation" if k == "operation" else k))
    return (get("input"), get("operation"), get("character") or "", get("output") or "")


def read_previous(path) -> dict:
    """The rows of a previous run's CSV by identity (a row cut short by a kill is dropped)."""
    p = pathlib.Path(path)
    if not p.exists():
        return {}
    rows = {}
    with open(p, newline="") as f:
        for row in csv.DictReader(f):
            if None in row.values() or not row.get("key") or row.get("status") not in ("ok", "cached", "failed"):
                continue
            rows[identity(row)] = row
    return rows


class ResultsWriter:
    """Appends rows to ``path`` (CSV, flushed per row); :meth:`close` writes ``.parquet``."""

    def __init__(self, path):
        self.path = pathlib.Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.file = open(self.path, "w", newline="")
        self.csv = csv.DictWriter(self.file, COLUMNS, extrasaction="ignore")
        self.csv.writeheader()
        self.file.flush()
        self.rows: list[dict] = []

    def write(self, row: dict) -> None:
        out = {}
        for k in COLUMNS:
            v = row.get(k, "")
            if v is None:
                v = ""
            elif isinstance(v, bool):
                v = int(v)  # upright: 1 or 0
            elif k in NUMERIC and v != "":
                v = f"{float(v):.6g}"
            out[k] = v
        self.csv.writerow(out)
        self.file.flush()
        self.rows.append(out)

    def close(self) -> pathlib.Path | None:
        self.file.close()
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            return None

        def typed(k, v):
            if v == "":
                return None
            if k in INTEGER:
                return int(float(v))
            if k in NUMERIC:
                return float(v)
            return str(v)

        table = pa.table({k: [typed(k, r[k]) for r in self.rows] for k in COLUMNS},
                         schema=pa.schema([(k, pa.int64() if k in INTEGER else pa.float64() if k in NUMERIC
                                            else pa.string()) for k in COLUMNS]))
        target = self.path.with_suffix(".parquet")
        tmp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
        pq.write_table(table, tmp)
        os.replace(tmp, target)
        return target


class Progress:
    """Count, rate, ETA and failures: a tqdm bar (terminal or Jupyter) when tqdm is installed and
    someone is looking, else a plain line on stderr at most once a second."""

    def __init__(self, total: int, enabled: bool = True, stream=None):
        self.total, self.done, self.failed = total, 0, 0
        self.enabled = enabled
        self.stream = stream or sys.stderr
        self.started = self.last = time.perf_counter()
        self.bar = None
        if enabled and total:
            try:
                from tqdm.auto import tqdm

                interactive = self.stream.isatty() or "ipykernel" in sys.modules
                if interactive:
                    self.bar = tqdm(total=total, unit="task", desc="rigkit batch", file=self.stream)
            except ImportError:
                pass

    def failure(self, message: str) -> None:
        line = f"rigkit: {message}"
        if self.bar is not None:
            self.bar.write(line, file=self.stream)
        else:
            print(line, file=self.stream, flush=True)

    def update(self, failed: bool) -> None:
        self.done += 1
        self.failed += failed
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix(failed=self.failed, refresh=False)
            return
        now = time.perf_counter()
        if now - self.last >= 1.0 or self.done == self.total:
            self.last = now
            rate = self.done / max(now - self.started, 1e-9)
            eta = (self.total - self.done) / rate if rate else 0.0
            print(f"rigkit batch: {self.done}/{self.total} ({100 * self.done / self.total:.0f}%), "
                  f"{rate:.1f}/s, ETA {eta:.0f} s, {self.failed} failed", file=self.stream, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
