#!/bin/sh
# Builds reference/rvo2/harness.cc against RVO2 2.0.3 (snape/RVO2, Apache-2.0, the commit below,
# whose meson.build says 2.0.3; the last tag is v2.0.2) fetched into a
# temporary folder: nothing of RVO2 enters the project. Prints the harness's path, for
# `rigkit bench crowd --rvo2 PATH`.
#   sh reference/rvo2/build.sh [OUT_DIR]     (default: ${TMPDIR:-/tmp}/rigkit-rvo2)
set -eu
here=$(cd "$(dirname "$0")" && pwd)
out=${1:-${TMPDIR:-/tmp}/rigkit-rvo2}
src=${RVO2_SRC:-$out/RVO2}
mkdir -p "$out"
commit=1c25b27258d191e26c2df83ff6e31abc8efbdaed
if [ ! -f "$src/src/RVO.h" ]; then
  git clone -q https://github.com/snape/RVO2 "$src" >&2
  git -C "$src" checkout -q "$commit" >&2
fi
# RVO2's CMake asks for 3.26; its sources need nothing but a C++ compiler. Without -fopenmp
# its step runs on one thread.
c++ -O3 -DNDEBUG -std=c++17 -I"$src/src" "$src"/src/*.cc "$here/harness.cc" -o "$out/harness"
echo "$out/harness"
