"""``python -m rigkit.batch`` (what ``rigkit batch`` runs):

    rigkit batch MANIFEST [--cluster URL] [--workers N] [--resume] [--results results.csv] [--quiet]
    rigkit batch convert --to glb|gltf|bvh|usda --out DIR [--scale S] [--workers N] [--cluster URL]
                         [--resume] [--results results.csv] INPUTS...

Exit status 1 when any task failed (each failure printed as ``rigkit: FILE: ELEMENT: problem``)
or the manifest is wrong; 0 when every task is ok or unchanged.
"""

from __future__ import annotations

import argparse
import sys


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--cluster", help="tcp://HOST:PORT (Dask), auto or ray://HOST:PORT (Ray); default: local processes")
    p.add_argument("--workers", type=int, help="local worker processes (default: one per core)")
    p.add_argument("--resume", action="store_true",
                   help="skip tasks whose output exists with unchanged inputs and options; redo failed ones")
    p.add_argument("--results", help="results table (.csv; a .parquet beside it when pyarrow is installed)")
    p.add_argument("--retries", type=int, help="times a task whose worker died is run again (default 2)")
    p.add_argument("--quiet", action="store_true", help="no progress line, no summary")


def main(argv=None) -> int:
    try:
        return _main(argv)
    except SystemExit as e:  # argparse: --help is 0, a usage error 1 (as every rigkit error)
        return 0 if e.code in (0, None) else 1


def _main(argv=None) -> int:
    from . import ManifestError, convert_plan, run

    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "convert":
        p = argparse.ArgumentParser(prog="rigkit batch convert",
                                    description="Convert every input to one format, in parallel.")
        p.add_argument("inputs", nargs="+", help="files or globs (quoted), or fsspec URLs")
        p.add_argument("--to", required=True, choices=["glb", "gltf", "bvh", "usda"])
        p.add_argument("--out", required=True, help="output folder (OUT/STEM.EXT)")
        p.add_argument("--scale", type=float, help="factor for BVH offsets and positions when reading BVH")
        _common(p)
        a = p.parse_args(argv[1:])
    else:
        p = argparse.ArgumentParser(prog="rigkit batch", description="Run a batch manifest (inputs x operations) locally or on Dask/Ray.",
                                    epilog="The one-operation form: rigkit batch convert --help. "
                                    "The manifest format: docs/batch.md.")
        p.add_argument("manifest", help="a .json or .toml manifest")
        _common(p)
        a = p.parse_args(argv)
    try:
        if argv and argv[0] == "convert":
            manifest = convert_plan(a.inputs, to=a.to, out=a.out, scale=a.scale, results=a.results)
        else:
            manifest = a.manifest
        summary = run(manifest, cluster=a.cluster, workers=a.workers, resume=a.resume,
                      results=a.results, retries=a.retries, progress=not a.quiet)
    except (ManifestError, ValueError, RuntimeError, OSError) as e:
        print(f"rigkit: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("rigkit: batch: interrupted; outputs written so far are complete (rerun with --resume)",
              file=sys.stderr)
        return 130
    if not a.quiet:
        print(summary.line(), file=sys.stderr)
    return 1 if summary.failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
