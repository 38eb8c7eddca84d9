"""Every ```python block of the README runs as written, in a temporary folder holding the shared
data files under their own names (and `walk.bvh`, the CMU walk the README's examples use)."""

import os
import re

import pytest

from conftest import ROOT

ALIASES = {"walk.bvh": "bvh/cmu_16_15_walk.bvh"}


def python_blocks():
    text = (ROOT / "README.md").read_text()
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)


def test_the_readme_has_python_blocks():
    assert python_blocks(), "README.md has no ```python block"


@pytest.mark.parametrize("index", range(len(python_blocks())))
def test_readme_python_block_runs(index, data, tmp_path, monkeypatch):
    for sub in ["gltf", "bvh", "collada", "fbx"]:
        for f in (data / sub).iterdir():
            (tmp_path / f.name).symlink_to(f)
    for alias, target in ALIASES.items():
        (tmp_path / alias).symlink_to(data / target)
    monkeypatch.chdir(tmp_path)
    code = python_blocks()[index]
    exec(compile(code, f"README.md python block {index}", "exec"), {"__name__": "readme"})
    assert os.path.exists("walking_man.glb") or "retarget" not in code
