"""Times ikpy on rigkit's IK reference problem, in the same run as rigkit, and prints the ratios.

The problem: an 8-hinge chain (0.25 m bones along +Y, axes z, x, z, x, ..., +/-100 deg) and 100
targets made by forward kinematics of seeded random angles. rigkit's example `ik_bench` writes
the chain, the angles, the targets and its own median solve times to JSON; this script checks
that ikpy's forward kinematics of the same angles lands on the same targets (so both solve the
same problem), then times ikpy from the straight rest pose, as rigkit does.

    pip install -r reference/ikpy/requirements.txt
    python3 reference/ikpy/bench_ikpy.py            # builds and runs the rigkit side too
    python3 reference/ikpy/bench_ikpy.py --rigkit-json out.json   # reuse a rigkit run
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import warnings

import numpy as np
from ikpy.chain import Chain
from ikpy.link import OriginLink, URDFLink

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def rigkit_run(path):
    cmd = ["cargo", "run", "--release", "-q", "-p", "rigkit", "--example", "ik_bench", "--", path]
    subprocess.run(cmd, cwd=ROOT, check=True)
    with open(path) as f:
        return json.load(f)


def ikpy_chain(spec):
    lo, hi = spec["range"]
    bone = spec["bone_length"]
    links = [OriginLink()]
    for i, axis in enumerate(spec["axes"]):
        offset = [0.0, 0.0 if i == 0 else bone, 0.0]
        links.append(URDFLink(f"j{i}", np.array(offset), np.zeros(3), rotation=np.array(axis), bounds=(lo, hi)))
    links.append(URDFLink("tip", np.array([0.0, bone, 0.0]), np.zeros(3), joint_type="fixed"))
    mask = [False] + [True] * len(spec["axes"]) + [False]
    return Chain(links, active_links_mask=mask)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rigkit-json", help="output of `cargo run --release -p rigkit-bench --example ik_bench -- FILE`")
    args = ap.parse_args()
    if args.rigkit_json:
        with open(args.rigkit_json) as f:
            data = json.load(f)
    else:
        data = rigkit_run(os.path.join(tempfile.mkdtemp(), "ik_reference.json"))
    warnings.filterwarnings("ignore")
    chain = ikpy_chain(data["chain"])
    n = len(data["chain"]["axes"])
    targets = np.array(data["targets"])
    # Same problem: ikpy's FK of rigkit's angles gives rigkit's targets.
    fk_gap = max(
        np.linalg.norm(chain.forward_kinematics([0.0] + list(a) + [0.0])[:3, 3] - t)
        for a, t in zip(data["angles"], targets)
    )
    print(f"ikpy FK vs rigkit targets: max gap {fk_gap:.2e} m")
    if fk_gap > 1e-5:
        sys.exit("the two chains differ")
    times, reached = [], 0
    for t in targets:
        start = time.perf_counter()
        q = chain.inverse_kinematics(target_position=t, initial_position=np.zeros(n + 2))
        times.append(time.perf_counter() - start)
        err = np.linalg.norm(chain.forward_kinematics(q)[:3, 3] - t)
        reached += err <= data["tolerance"]
    med = float(np.median(times)) * 1e9
    print(f"ikpy 4.2.1 inverse_kinematics: median {med / 1e6:.2f} ms per solve, reached 1 mm on {reached}/{len(targets)}")
    for name, ns in data["rigkit_median_ns"].items():
        if "two-bone" in name:
            continue
        print(f"  rigkit {name:<24} median {ns / 1e3:8.2f} us  -> ikpy / rigkit = {med / ns:,.0f}x")


if __name__ == "__main__":
    main()
