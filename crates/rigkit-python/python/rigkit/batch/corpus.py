"""A reproducible scale corpus of BVH takes made from a few real ones (docs/batch.md).

    python -m rigkit.batch.corpus --from ../shared/data/bvh --out /tmp/corpus --takes 1000 --corrupt 3

Each take is a window of 1-2 s of one source take, changed in one of five ways: ``original``,
``warp`` (time-warped: resampled along a smooth monotone warp, angles unwrapped before
interpolation), ``mirror`` (reflected through the x = 0 plane: x offsets and x positions negated,
y and z rotations negated, Left/Right names swapped), ``noise`` (Gaussian noise on every channel,
0.4 degrees and 0.05 file units) or ``reorder`` (the rotation channels rewritten in another
Euler order with the same rotations, the root's position channels permuted). The first
``--corrupt`` takes of the list are made unreadable in different ways (truncated data,
a bad number, a broken hierarchy, a frame count that lies). The same seed gives the same bytes.
``corpus.json`` beside the takes lists every take, its source, variant and whether it is corrupt.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import re

import numpy as np

VARIANTS = ("original", "warp", "mirror", "noise", "reorder")
CORRUPTIONS = ("truncated", "bad-number", "broken-hierarchy", "short-frames")
AXES = {"X": 0, "Y": 1, "Z": 2}


class Bvh:
    """A BVH file as hierarchy lines, the channel list and the motion matrix (frames x channels)."""

    def __init__(self, text: str, name: str):
        head, sep, motion = text.partition("MOTION")
        if not sep:
            raise ValueError(f"{name}: no MOTION section")
        self.lines = head.rstrip().splitlines()
        self.channels: list[tuple[int, str]] = []  # (line index, channel name)
        for i, line in enumerate(self.lines):
            parts = line.split()
            if parts and parts[0] == "CHANNELS":
                self.channels += [(i, c) for c in parts[2:]]
        rows = motion.strip().splitlines()
        self.frame_time = float(rows[1].split(":")[1])
        self.data = np.array([[float(v) for v in r.split()] for r in rows[2:] if r.strip()])
        if self.data.shape[1] != len(self.channels):
            raise ValueError(f"{name}: {self.data.shape[1]} values per frame, {len(self.channels)} channels")

    def text(self) -> str:
        out = "\n".join(self.lines) + "\nMOTION\n"
        out += f"Frames: {len(self.data)}\nFrame Time: {self.frame_time:.6f}\n"
        return out + "".join(" ".join(f"{v:.4f}" for v in row) + "\n" for row in self.data)

    def rotation_groups(self):
        """Per CHANNELS line with rotations: (line, column indices in listed order, axes string)."""
        groups: dict[int, list[tuple[int, str]]] = {}
        for col, (line, name) in enumerate(self.channels):
            if name.endswith("rotation"):
                groups.setdefault(line, []).append((col, name[0]))
        return [(line, [c for c, _ in g], "".join(a for _, a in g)) for line, g in groups.items()]

    def set_channels(self, line: int, names: list[str]) -> None:
        indent = self.lines[line][: len(self.lines[line]) - len(self.lines[line].lstrip())]
        self.lines[line] = f"{indent}CHANNELS {len(names)} {' '.join(names)}"


def _axis_matrix(axis: int, angle: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    m = np.zeros(angle.shape + (3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    m[..., axis, axis] = 1.0
    m[..., i, i], m[..., j, j] = c, c
    m[..., i, j], m[..., j, i] = -s, s
    return m


def euler_to_matrix(degrees: np.ndarray, order: str) -> np.ndarray:
    """BVH convention: R = R_order[0] @ R_order[1] @ R_order[2] (degrees, shape (N, 3))."""
    r = np.radians(degrees)
    m = _axis_matrix(AXES[order[0]], r[:, 0])
    for k in (1, 2):
        m = m @ _axis_matrix(AXES[order[k]], r[:, k])
    return m


def matrix_to_euler(m: np.ndarray, order: str) -> np.ndarray:
    """The inverse of :func:`euler_to_matrix` for a Tait-Bryan order (three different axes)."""
    i, j, k = (AXES[a] for a in order)
    s = 1.0 if (i, j, k) in ((0, 1, 2), (1, 2, 0), (2, 0, 1)) else -1.0
    beta = np.arcsin(np.clip(s * m[:, i, k], -1.0, 1.0))
    alpha = np.arctan2(-s * m[:, j, k], m[:, k, k])
    gamma = np.arctan2(-s * m[:, i, j], m[:, i, i])
    return np.degrees(np.stack([alpha, beta, gamma], axis=1))


def _warp(bvh: Bvh, rng: np.random.Generator) -> None:
    n = len(bvh.data)
    factor = rng.uniform(0.8, 1.25)
    m = max(2, int(round(n * factor)))
    u = np.linspace(0.0, 1.0, m)
    a = rng.uniform(-0.1, 0.1)  # |a| * 2 pi < 1: the warp stays monotone
    w = np.clip(u + a * np.sin(2 * np.pi * u) / (2 * np.pi) * 0.9, 0.0, 1.0) * (n - 1)
    rot = np.array([name.endswith("rotation") for _, name in bvh.channels])
    src = bvh.data.copy()
    src[:, rot] = np.degrees(np.unwrap(np.radians(src[:, rot]), axis=0))
    x = np.arange(n)
    bvh.data = np.stack([np.interp(w, x, src[:, c]) for c in range(src.shape[1])], axis=1)


def _swap_sides(name: str) -> str:
    if "Left" in name or "Right" in name:
        return name.replace("Left", "\0").replace("Right", "Left").replace("\0", "Right")
    if re.match(r"^[LR][A-Z]", name):
        return {"L": "R", "R": "L"}[name[0]] + name[1:]
    return name


def _mirror(bvh: Bvh) -> None:
    for i, line in enumerate(bvh.lines):
        parts = line.split()
        indent = line[: len(line) - len(line.lstrip())]
        if parts and parts[0] == "OFFSET":
            x = -float(parts[1])
            bvh.lines[i] = f"{indent}OFFSET {x:.6f} {parts[2]} {parts[3]}"
        elif len(parts) == 2 and parts[0] in ("ROOT", "JOINT"):
            bvh.lines[i] = f"{indent}{parts[0]} {_swap_sides(parts[1])}"
    for col, (_, name) in enumerate(bvh.channels):
        if name in ("Xposition", "Yrotation", "Zrotation"):
            bvh.data[:, col] *= -1.0


def _noise(bvh: Bvh, rng: np.random.Generator) -> None:
    sigma = np.array([0.4 if name.endswith("rotation") else 0.05 for _, name in bvh.channels])
    bvh.data = bvh.data + rng.normal(size=bvh.data.shape) * sigma


def _reorder(bvh: Bvh, rng: np.random.Generator) -> None:
    orders = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"]
    for line, cols, order in bvh.rotation_groups():
        new = str(rng.choice([o for o in orders if o != order]))
        m = euler_to_matrix(bvh.data[:, cols], order)
        angles = matrix_to_euler(m, new)
        assert np.abs(euler_to_matrix(angles, new) - m).max() < 1e-9, "Euler re-ordering does not round-trip"
        # The columns of one CHANNELS line are contiguous: positions (permuted) first, then rotations.
        mine = [c for c, (li, _) in enumerate(bvh.channels) if li == line]
        pcols = [c for c in mine if bvh.channels[c][1].endswith("position")]
        pcols = [pcols[int(k)] for k in rng.permutation(len(pcols))]
        names = [bvh.channels[c][1] for c in pcols] + [f"{a}rotation" for a in new]
        block = np.concatenate([bvh.data[:, pcols], angles], axis=1)
        bvh.data[:, mine[0]:mine[0] + len(mine)] = block
        for k, name in enumerate(names):
            bvh.channels[mine[0] + k] = (line, name)
        bvh.set_channels(line, names)


def _corrupt(text: str, how: str) -> str:
    head, _, motion = text.partition("MOTION")
    rows = motion.strip().splitlines()
    if how == "truncated":  # cut in the middle of a frame
        body = "\n".join(rows)
        return head + "MOTION\n" + body[: len(body) * 2 // 3]
    if how == "bad-number":
        parts = rows[3].split()
        parts[len(parts) // 2] = "1.2.3"
        rows[3] = " ".join(parts)
        return head + "MOTION\n" + "\n".join(rows) + "\n"
    if how == "broken-hierarchy":  # a CHANNELS line that lists fewer channels than it counts
        return re.sub(r"CHANNELS 3 (\w+) (\w+) (\w+)", r"CHANNELS 3 \1 \2", text, count=1)
    if how == "short-frames":  # the header promises more frames than there are
        n = len(rows) - 2
        rows[0] = f"Frames: {n + 25}"
        return head + "MOTION\n" + "\n".join(rows) + "\n"
    raise ValueError(how)


def generate(source_dir, out_dir, takes: int = 200, corrupt: int = 3, seed: int = 26) -> list[dict]:
    """Writes ``takes`` BVH files into ``out_dir`` (and corpus.json); returns the takes' records."""
    sources = sorted(pathlib.Path(source_dir).glob("*.bvh"))
    if not sources:
        raise FileNotFoundError(f"{source_dir}: no .bvh file to make a corpus from")
    if corrupt > takes:
        raise ValueError(f"corrupt: {corrupt} is more than the {takes} takes")
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    parsed = [Bvh(p.read_text(), str(p)) for p in sources]
    rng = np.random.default_rng(seed)
    records = []
    for i in range(takes):
        s = i % len(sources)
        variant = VARIANTS[(i // len(sources)) % len(VARIANTS)]
        src = parsed[s]
        bvh = Bvh.__new__(Bvh)
        bvh.lines, bvh.channels, bvh.frame_time = list(src.lines), list(src.channels), src.frame_time
        seconds = rng.uniform(1.0, 2.0)
        n = min(len(src.data), max(10, int(seconds / src.frame_time)))
        start = int(rng.integers(0, len(src.data) - n + 1))
        bvh.data = src.data[start:start + n].copy()
        if variant == "warp":
            _warp(bvh, rng)
        elif variant == "mirror":
            _mirror(bvh)
        elif variant == "noise":
            _noise(bvh, rng)
        elif variant == "reorder":
            _reorder(bvh, rng)
        text = bvh.text()
        broken = CORRUPTIONS[i % len(CORRUPTIONS)] if i < corrupt else None
        if broken:
            text = _corrupt(text, broken)
        name = f"take_{i:04d}_{sources[s].stem}_{variant}{'_corrupt' if broken else ''}.bvh"
        tmp = out / f".{name}.tmp"
        tmp.write_text(text)
        os.replace(tmp, out / name)
        records.append({"file": name, "source": sources[s].name, "variant": variant,
                        "start": start, "frames": len(bvh.data), "corrupt": broken})
    (out / "corpus.json").write_text(json.dumps({"seed": seed, "takes": records}, indent=1) + "\n")
    return records


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m rigkit.batch.corpus", description=__doc__.split("\n\n")[0])
    p.add_argument("--from", dest="source", default=os.environ.get("RIGKIT_DATA", "../shared/data") + "/bvh")
    p.add_argument("--out", required=True)
    p.add_argument("--takes", type=int, default=200)
    p.add_argument("--corrupt", type=int, default=3)
    p.add_argument("--seed", type=int, default=26)
    a = p.parse_args(argv)
    records = generate(a.source, a.out, a.takes, a.corrupt, a.seed)
    print(f"wrote {len(records)} takes ({sum(1 for r in records if r['corrupt'])} corrupt) to {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
