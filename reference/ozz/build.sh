#!/bin/sh
# Builds reference/ozz/harness.cc and clips.cc against ozz-animation 0.16.0 (guillaumeblanc/ozz-animation,
# MIT, tag 0.16.0 = the commit below), twice: plain (SSE2, the x86-64 baseline) and with
# -march=native. ozz's sources are exported into a temporary folder: nothing of ozz enters the
# project. Prints the folder holding `harness-sse2` and `harness-native` (for
# `rigkit bench core --ozz DIR` and `bench ik`) and `clips-sse2` and `clips-native` (for
# `rigkit bench clip --ozz DIR`).
#   sh reference/ozz/build.sh [OUT_DIR]      (default: ${TMPDIR:-/tmp}/rigkit-ozz)
# OZZ_SRC: an ozz checkout already on disk: a source tree (with CMakeLists.txt) at 0.16.0, or a
# git directory holding the tag (a bare mirror); else the tag is cloned from GitHub.
# Builds with `nice -n 15` and one job (`JOBS`, default 1): the machine is shared.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
out=${1:-${TMPDIR:-/tmp}/rigkit-ozz}
jobs=${JOBS:-1}
tag=0.16.0
commit=6cbdc790123aa4731d82e255df187b3a8a808256
mkdir -p "$out"
src=$out/ozz-$tag
if [ ! -f "$src/CMakeLists.txt" ]; then
  if [ -n "${OZZ_SRC:-}" ] && [ -f "$OZZ_SRC/CMakeLists.txt" ]; then
    src=$OZZ_SRC
  else
    git_dir=${OZZ_SRC:-}
    if [ -z "$git_dir" ]; then
      git_dir=$out/ozz.git
      [ -d "$git_dir" ] || git clone -q --bare --branch "$tag" --depth 1 \
        https://github.com/guillaumeblanc/ozz-animation "$git_dir" >&2
    fi
    got=$(git --git-dir="$git_dir" rev-parse "$tag^{commit}")
    [ "$got" = "$commit" ] || { echo "ozz $tag is $got, expected $commit" >&2; exit 1; }
    # The media/fbx objects are not needed (and absent from some snapshots).
    mkdir -p "$src.part"
    git --git-dir="$git_dir" archive "$tag" -- CMakeLists.txt src include extern build-utils \
      media/bin LICENSE.md README.md | tar -x -C "$src.part"
    mv "$src.part" "$src"
  fi
fi
for flavour in sse2 native; do
  build=$out/build-$flavour
  flags=
  [ "$flavour" = native ] && flags=-march=native
  if [ ! -f "$build/build.ninja" ]; then
    cmake -S "$src" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_CXX_FLAGS="$flags" -Dozz_build_samples=OFF -Dozz_build_fbx=OFF \
      -Dozz_build_gltf=OFF -Dozz_build_tests=OFF -Dozz_build_tools=OFF -Dozz_build_howtos=OFF \
      -Dozz_build_postfix=OFF >&2
  fi
  nice -n 15 ninja -C "$build" -j "$jobs" ozz_base ozz_animation ozz_geometry \
    ozz_animation_offline >&2
  libs=
  for lib in ozz_animation_offline ozz_geometry ozz_animation ozz_base; do
    libs="$libs $(find "$build/src" -name "lib$lib.a" | head -n 1)"
  done
  for prog in harness clips; do
    # shellcheck disable=SC2086
    nice -n 15 c++ -O3 -DNDEBUG -std=c++17 $flags -I"$src/include" "$here/$prog.cc" $libs \
      -o "$out/$prog-$flavour.part"
    mv "$out/$prog-$flavour.part" "$out/$prog-$flavour"
  done
done
echo "$out"
