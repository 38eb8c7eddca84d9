"""usd-core (PyPI, 26.x) as the reference for rigkit's UsdSkel export.

For every shared glTF, FBX and Collada model: `rigkit convert MODEL out/usd/NAME.usda`, then
  1. every registered validator of `pxr.UsdValidation` on the stage (errors are counted by
     name; warnings listed);
  2. UsdSkel's own skinning (`UsdSkel.Cache` + `SkinningQuery.ComputeSkinnedPoints`) at the
     first, middle and last key of the first clip (the skeleton's animation source), or the
     rest pose without clips, against `rigkit skin MODEL --clip 0 --time T` (LBS), as the
     largest distance over the bounding-box diagonal of rigkit's points.
  3. the same two checks on the `.usdc` (crate format) the Python package writes from that
     `.usda` (`rigkit.usd.usda_to_usdc`, usd-core's own writer; loaded from its file here, so
     the compiled rigkit module is not needed).
Writes `reference/usd/usd_validation.json` (committed; read by the Rust test usd_export).

Run:  python3.11 -m venv /tmp/usd && /tmp/usd/bin/pip install usd-core numpy
      /tmp/usd/bin/python reference/usd/validate_usd.py [RIGKIT] [DATA_DIR]
(usd-core with numpy installs ~300 MB, so `make test` reads the committed output instead.)
"""

import glob
import importlib.util
import json
import os
import subprocess
import sys

import numpy as np
from pxr import Usd, UsdSkel, UsdValidation

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
RIGKIT = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "target", "release", "rigkit")
DATA = sys.argv[2] if len(sys.argv) > 2 else os.path.join(ROOT, "..", "shared", "data")
OUT = os.path.join(ROOT, "out", "usd")
_spec = importlib.util.spec_from_file_location(
    "rigkit_usd", os.path.join(ROOT, "crates", "rigkit-python", "python", "rigkit", "usd.py")
)
rigkit_usd = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(rigkit_usd)


def rigkit_skin(model, time):
    path = os.path.join(OUT, "skin.json")
    cmd = [RIGKIT, "skin", model, "--out", path]
    if time is not None:
        cmd += ["--clip", "0", "--time", repr(time)]
    subprocess.run(cmd, check=True, capture_output=True)
    with open(path) as f:
        return [np.array(m["positions"], dtype=np.float64) for m in json.load(f)["meshes"]]


def usd_skin(stage, time_code):
    cache = UsdSkel.Cache()
    root = UsdSkel.Root(stage.GetPrimAtPath("/Root"))
    cache.Populate(root, Usd.TraverseInstanceProxies())
    out = []
    for binding in cache.ComputeSkelBindings(root, Usd.TraverseInstanceProxies()):
        sq = cache.GetSkelQuery(binding.GetSkeleton())
        xforms = sq.ComputeSkinningTransforms(time_code)
        for target in binding.GetSkinningTargets():
            prim = target.GetPrim()
            points = prim.GetAttribute("points").Get(time_code)
            skinned = target.ComputeSkinnedPoints(xforms, points, time_code)
            if not skinned:
                raise RuntimeError(f"ComputeSkinnedPoints failed on {prim.GetPath()}")
            out.append((str(prim.GetPath()), np.array(points, dtype=np.float64)))
    out.sort(key=lambda p: int(p[0].split("/")[-1][4:].split("_")[0]))
    return [p for _, p in out]


def key_times(stage):
    anim = stage.GetPrimAtPath("/Root").GetChildren()[0].GetChildren()
    anim = [p for p in anim if p.GetTypeName() == "SkelAnimation"]
    if not anim:
        return [], 0.0
    codes = anim[0].GetAttribute("rotations").GetTimeSamples()
    picks = sorted({codes[0], codes[len(codes) // 2], codes[-1]})
    return picks, codes[0]


def check_stage(model, usda, validators):
    name = os.path.basename(model)
    stage = Usd.Stage.Open(usda)
    errors = UsdValidation.ValidationContext(validators).Validate(stage)
    kinds = {}
    for e in errors:
        key = f"{e.GetType()}:{e.GetName()}"
        kinds[key] = kinds.get(key, 0) + 1
    n_errors = sum(1 for e in errors if e.GetType() == UsdValidation.ValidationErrorType.Error)
    tcps = stage.GetTimeCodesPerSecond()
    worst = 0.0
    samples = []
    times, first = key_times(stage)
    for code in times or [None]:
        # `rigkit skin --time` counts from the clip's start, the first time sample.
        t = None if code is None else (code - first) / tcps
        theirs = usd_skin(stage, Usd.TimeCode.Default() if code is None else code)
        # `rigkit skin` refuses a file with no skinned mesh; USD then has none to compare either.
        ours = rigkit_skin(model, t) if theirs else []
        if len(ours) != len(theirs):
            raise RuntimeError(f"{name}: rigkit skins {len(ours)} meshes, USD {len(theirs)}")
        allp = np.concatenate(ours) if ours else np.zeros((1, 3))
        diag = float(np.linalg.norm(allp.max(0) - allp.min(0))) or 1.0
        err_d = max((float(np.linalg.norm(a - b, axis=1).max()) if len(a) else 0.0) for a, b in zip(ours, theirs)) if ours else 0.0
        samples.append({"time": t, "max_error_over_diagonal": err_d / diag})
        worst = max(worst, err_d / diag)
    return n_errors, kinds, ours, samples, worst


def main():
    os.makedirs(OUT, exist_ok=True)
    validators = UsdValidation.ValidationRegistry().GetOrLoadAllValidators()
    models = sorted(
        glob.glob(os.path.join(DATA, "gltf", "*.gl*"))
        + glob.glob(os.path.join(DATA, "fbx", "*.fbx"))
        + glob.glob(os.path.join(DATA, "collada", "*.dae"))
    )
    results = []
    for model in models:
        name = os.path.basename(model)
        usda = os.path.join(OUT, os.path.splitext(name)[0] + ".usda")
        subprocess.run([RIGKIT, "convert", model, usda], check=True, capture_output=True)
        usdc = os.path.splitext(usda)[0] + ".usdc"
        rigkit_usd.usda_to_usdc(usda, usdc)
        checked = {}
        for kind, path in (("usda", usda), ("usdc", usdc)):
            checked[kind] = check_stage(model, path, validators)
        n_errors, kinds, ours, samples, worst = checked["usda"]
        c_errors, c_kinds, _, _, c_worst = checked["usdc"]
        results.append(
            {
                "model": name,
                "validation_errors": n_errors,
                "findings": kinds,
                "skinned_meshes": len(ours),
                "samples": samples,
                "worst_error_over_diagonal": worst,
                "usdc": {
                    "crate_format": rigkit_usd.is_usdc(usdc),
                    "validation_errors": c_errors,
                    "findings": c_kinds,
                    "worst_error_over_diagonal": c_worst,
                },
            }
        )
        print(f"{name}: {n_errors} validation errors {kinds}; skinned {len(ours)} meshes, worst {worst:.2e} of the diagonal; "
              f".usdc {c_errors} errors, worst {c_worst:.2e}")
    with open(os.path.join(HERE, "usd_validation.json"), "w") as f:
        json.dump({"usd_core": ".".join(map(str, Usd.GetVersion())), "validators": len(validators), "models": results}, f, indent=1)


main()
