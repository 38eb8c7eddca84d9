"""Strip PNGs for every retarget pair of `tests/retarget.rs::every_pair`, and one contact sheet per motion.

    python docs/bench/retarget_strips.py RIGKIT_BIN OUT_DIR

Runs `rigkit retarget --strip` for each of the 13 motions (10 BVH takes and 3 glTF clips) onto
each of the 10 humanoid characters (4 shared models and 6 test rigs), the pairs the test checks,
then pastes the 10 strips of each motion, scaled down, into `OUT_DIR/sheet_<motion>.png` (two
columns, five rows, a caption per strip). The full-size strips stay in `OUT_DIR/strips/`.
Needs Pillow (`pip install pillow`); RIGKIT_DATA points at the shared data as for the tests.
"""

import os
import subprocess
import sys
from pathlib import Path

from PIL import Image, ImageDraw

ROOT = Path(__file__).resolve().parents[2]
DATA = Path(os.environ.get("RIGKIT_DATA", ROOT.parent / "shared" / "data"))
RIGS = ROOT / "crates" / "rigkit" / "tests" / "rigs"

GLTF_CLIPS = [("CesiumMan.glb", "0"), ("RiggedFigure.glb", "0"), ("KayKit_Knight.glb", "Walking_A")]
CHARACTERS = [DATA / "gltf" / f for f in ("KayKit_Knight.glb", "CesiumMan.glb", "RiggedFigure.glb")]
CHARACTERS += [DATA / "collada" / "gz_walk_human.dae"]
CHARACTERS += [RIGS / f for f in ("t_pose.glb", "a_pose.glb", "z_up_rolled.glb", "mixamo.glb", "kit.glb", "low_poly.glb")]
SCALE = 0.45


def motions():
    for p in sorted((DATA / "bvh").glob("*.bvh")):
        yield p.stem, p, None
    for f, clip in GLTF_CLIPS:
        yield f"{Path(f).stem}_{clip}", DATA / "gltf" / f, clip


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: retarget_strips.py RIGKIT_BIN OUT_DIR")
    rigkit, out = sys.argv[1], Path(sys.argv[2])
    (out / "strips").mkdir(parents=True, exist_ok=True)
    failed = 0
    for name, motion, clip in motions():
        tiles = []
        for character in CHARACTERS:
            png = out / "strips" / f"{name}__{character.stem}.png"
            cmd = [rigkit, "retarget", "--motion", str(motion), "--onto", str(character),
                   "--out", str(out / "strips" / "last.glb"), "--strip", str(png)]
            if clip is not None:
                cmd += ["--clip", clip]
            r = subprocess.run(cmd, capture_output=True, text=True)
            if r.returncode != 0:
                failed += 1
                print(f"FAIL {name} onto {character.name}: {r.stderr.strip()}")
                continue
            tile = Image.open(png).convert("RGB")
            tile = tile.resize((int(tile.width * SCALE), int(tile.height * SCALE)), Image.LANCZOS)
            tiles.append((f"{name} onto {character.name}", tile))
        if not tiles:
            continue
        w, h = tiles[0][1].size
        caption = 16
        sheet = Image.new("RGB", (2 * w, 5 * (h + caption)), "white")
        draw = ImageDraw.Draw(sheet)
        for i, (label, tile) in enumerate(tiles):
            x, y = (i % 2) * w, (i // 2) * (h + caption)
            draw.text((x + 4, y + 2), label, fill="black")
            sheet.paste(tile, (x, y + caption))
        sheet.quantize(64).save(out / f"sheet_{name}.png", optimize=True)
        print(f"wrote {out / f'sheet_{name}.png'} ({len(tiles)} pairs)")
    (out / "strips" / "last.glb").unlink(missing_ok=True)
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
