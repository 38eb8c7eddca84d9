#!/bin/sh
# Retarget speed, two binaries side by side: `rigkit retarget` of the same inputs run in turns
# (OLD, NEW, OLD, NEW, ...), each run alone under the shared timing lock; prints every run's
# µs per frame (as the command reports it) and wall-clock seconds, then the medians and the ratio.
#   docs/bench/retarget_ab.sh OLD_BIN NEW_BIN [RUNS] [MOTION] [CHARACTER]
# OLD 7a3dacd (before the retarget rewrite 2f331ce) times retarget_onto, which builds both rigs
# (deforming joints, grounds by skinning the rest pose); NEW times retarget_rigs after the rigs
# are built, so the wall-clock column is the like-for-like one.
set -eu
old=$1
new=$2
runs=${3:-7}
data=${RIGKIT_DATA:-$(dirname "$0")/../../../shared/data}
motion=${4:-$data/bvh/cmu_131_01_start_walk_stop.bvh}
onto=${5:-$data/gltf/KayKit_Knight.glb}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
one() {
    # one BIN LABEL: appends "µs_per_frame wall_s" to $tmp/LABEL
    s=$(date +%s.%N)
    flock /tmp/rigkit-timing.lock "$1" retarget --motion "$motion" --onto "$onto" --out "$tmp/out.glb" \
        >/dev/null 2>"$tmp/err"
    e=$(date +%s.%N)
    us=$(sed -n 's/.*frames, \([0-9.]*\) µs per frame.*/\1/p' "$tmp/err")
    echo "$us $(echo "$e - $s" | bc -l)" >>"$tmp/$2"
    printf '%s run: %s µs/frame, %.3f s wall\n' "$2" "$us" "$(echo "$e - $s" | bc -l)"
}
i=0
while [ $i -lt "$runs" ]; do
    one "$old" old
    one "$new" new
    i=$((i + 1))
done
median() { sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }
ou=$(cut -d' ' -f1 "$tmp/old" | median); nu=$(cut -d' ' -f1 "$tmp/new" | median)
ow=$(cut -d' ' -f2 "$tmp/old" | median); nw=$(cut -d' ' -f2 "$tmp/new" | median)
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
printf 'median of %s runs: old %s µs/frame, new %s µs/frame (new/old %.2f); wall old %.3f s, new %.3f s (new/old %.2f)\n' \
    "$runs" "$ou" "$nu" "$(echo "$nu / $ou" | bc -l)" "$ow" "$nw" "$(echo "$nw / $ow" | bc -l)"
