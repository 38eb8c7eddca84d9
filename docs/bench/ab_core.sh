#!/bin/sh
# Same-run A/B of `rigkit bench core` for two binaries (issue 17: restructuring keeps the rows
# within noise). Runs A and B in turns, ROUNDS times each, each run under the shared timing
# lock, and prints per row the median over rounds of the "vs scalar" speed-up (the figure over
# its scalar baseline timed in the same run, so host load mostly cancels) for A and B, and B/A.
#   sh docs/bench/ab_core.sh ROUNDS A_BIN B_BIN [extra bench arguments]
rounds=$1; a=$2; b=$3; shift 3
tmp=$(mktemp -d) || exit 1
i=0
while [ "$i" -lt "$rounds" ]; do
  for side in a b; do
    bin=$a; [ $side = b ] && bin=$b
    flock /tmp/rigkit-timing.lock "$bin" bench core "$@" > "$tmp/run" || { echo "$bin bench core failed" >&2; exit 1; }
    # name (first 28 columns) and the first field ending in x (vs scalar)
    awk -v side=$side 'NR > 3 && /x / { name = substr($0, 1, 28); sub(/ +$/, "", name);
      for (f = 1; f <= NF; f++) if ($f ~ /^[0-9.]+x$/) { v = $f; sub(/x$/, "", v); print side "\t" name "\t" v; break } }' "$tmp/run" >> "$tmp/rows"
  done
  i=$((i + 1))
done
cut -f2 "$tmp/rows" | awk '!seen[$0]++' | while IFS= read -r name; do
  ma=$(awk -F'\t' -v n="$name" '$1 == "a" && $2 == n {print $3}' "$tmp/rows" | sort -g | awk '{v[NR] = $1} END {print v[int((NR + 1) / 2)]}')
  mb=$(awk -F'\t' -v n="$name" '$1 == "b" && $2 == n {print $3}' "$tmp/rows" | sort -g | awk '{v[NR] = $1} END {print v[int((NR + 1) / 2)]}')
  echo "$name|$ma|$mb" | awk -F'|' '{printf "%-28s A %6.2fx  B %6.2fx  B/A %.3f\n", $1, $2, $3, $3 / $2}'
done
rm -rf "$tmp"
