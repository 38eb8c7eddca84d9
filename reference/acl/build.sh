#!/bin/sh
# Builds reference/acl/harness.cc against ACL 2.1.0 (nfrechette/acl, MIT, tag v2.1.0 = the
# commit below) and its submodule rtm (nfrechette/rtm, MIT, the commit ACL v2.1.0 pins).
# ACL and rtm are header-only: their headers are exported into a temporary folder and nothing
# of them enters the project. (ACL's other submodules, sjson-cpp, catch2 and benchmark, serve
# its tools and tests; the harness needs none of them.) Prints the harness's path, for
# `rigkit bench clip --acl PATH`.
#   sh reference/acl/build.sh [OUT_DIR]      (default: ${TMPDIR:-/tmp}/rigkit-acl)
# ACL_SRC: a git directory holding the tag (a bare mirror) or a source tree at v2.1.0 with
# external/rtm filled; RTM_SRC: a git directory holding rtm's commit (when ACL_SRC is a git
# directory). Without them both are cloned from GitHub.
# Builds with `nice -n 15` (the machine is shared), -O3, plain x86-64 (SSE2) flags.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
out=${1:-${TMPDIR:-/tmp}/rigkit-acl}
tag=v2.1.0
commit=414689d5cff4286a7898487a46dc5e48005d38da
rtm_commit=d7982f2b2524feeb322f424b29cf43df30b5d5b7
mkdir -p "$out"
src=$out/acl-2.1.0
if [ ! -f "$src/includes/acl/compression/compress.h" ]; then
  if [ -n "${ACL_SRC:-}" ] && [ -f "$ACL_SRC/includes/acl/compression/compress.h" ]; then
    src=$ACL_SRC
  else
    git_dir=${ACL_SRC:-}
    if [ -z "$git_dir" ]; then
      git_dir=$out/acl.git
      [ -d "$git_dir" ] || git clone -q --bare --branch "$tag" --depth 1 \
        https://github.com/nfrechette/acl "$git_dir" >&2
    fi
    got=$(git --git-dir="$git_dir" rev-parse "$tag^{commit}")
    [ "$got" = "$commit" ] || { echo "acl $tag is $got, expected $commit" >&2; exit 1; }
    pinned=$(git --git-dir="$git_dir" ls-tree "$tag" external/rtm | awk '{print $3}')
    [ "$pinned" = "$rtm_commit" ] || { echo "acl $tag pins rtm $pinned, expected $rtm_commit" >&2; exit 1; }
    rtm_dir=${RTM_SRC:-}
    if [ -z "$rtm_dir" ]; then
      rtm_dir=$out/rtm.git
      if [ ! -d "$rtm_dir" ]; then
        git init -q --bare "$rtm_dir"
        git --git-dir="$rtm_dir" fetch -q --depth 1 https://github.com/nfrechette/rtm "$rtm_commit" >&2
      fi
    fi
    rm -rf "$src.part"
    mkdir -p "$src.part/external/rtm"
    git --git-dir="$git_dir" archive "$tag" -- includes LICENSE | tar -x -C "$src.part"
    git --git-dir="$rtm_dir" archive "$rtm_commit" -- includes LICENSE | tar -x -C "$src.part/external/rtm"
    mv "$src.part" "$src"
  fi
fi
nice -n 15 c++ -O3 -DNDEBUG -std=c++17 -I"$src/includes" -I"$src/external/rtm/includes" \
  "$here/harness.cc" -o "$out/harness.part"
mv "$out/harness.part" "$out/harness"
echo "$out/harness"
