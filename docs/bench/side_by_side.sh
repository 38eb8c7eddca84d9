#!/bin/sh
# A/B of two builds on this 2-core host: runs A and B at the same time, one per core, ROUNDS
# times, and prints each pair of "total" rates and the median of B/A. Both see the same minute of
# the host's noise (±10-20% from minute to minute here), which turns in sequence do not.
#   sh docs/bench/side_by_side.sh ROUNDS "A command" "B command"
# e.g. copies of target/release/examples/crowd_jam from two commits, with the same arguments.
rounds=$1; a=$2; b=$3
tmp=$(mktemp -d) || exit 1
i=0
while [ "$i" -lt "$rounds" ]; do
  sh -c "$a" > "$tmp/a" & sh -c "$b" > "$tmp/b" & wait
  ra=$(grep -o 'total [0-9.]*' "$tmp/a" | awk '{print $2}')
  rb=$(grep -o 'total [0-9.]*' "$tmp/b" | awk '{print $2}')
  [ -n "$ra" ] && [ -n "$rb" ] || { echo "no 'total' rate in the output" >&2; rm -rf "$tmp"; exit 1; }
  echo "$ra $rb" | awk '{printf "A %.3f  B %.3f  B/A %.3f\n", $1, $2, $2 / $1}' | tee -a "$tmp/pairs"
  i=$((i + 1))
done
sort -n -k6 "$tmp/pairs" | awk '{r[NR] = $6} END {printf "B/A median %.3f (min %.3f, max %.3f, %d pairs)\n", r[int((NR + 1) / 2)], r[1], r[NR], NR}'
rm -rf "$tmp"
