#!/bin/sh
# sh docs/bench/ab_core_times.sh ROUNDS A_BIN B_BIN [SAMPLES]: `bench core` of A and B in turns, each run under the timing lock.
# Per row, medians over rounds of: the median sample's time, the vs-scalar speed-up, and the best
# sample's figure. "speed B/A" > 1 means B faster.
rounds=$1; a=$2; b=$3; samples=${4:-11}
tmp=$(mktemp -d)
i=0
while [ $i -lt $rounds ]; do
  for side in a b; do
    bin=$a; [ $side = b ] && bin=$b
    flock /tmp/rigkit-timing.lock $bin bench core --samples $samples > $tmp/run
    head -1 $tmp/run | awk -v s=$side '{print s, $(NF-2)}' >> $tmp/loads
    awk -v side=$side 'NR > 5 { if (!match($0, / +[0-9.]+ (µs|ms|ns|s) /)) next; name = substr($0, 1, RSTART - 1); rest = substr($0, RSTART);
       n = split(rest, f, " "); t = f[1]; if (f[2] == "ms") t *= 1000; if (f[2] == "ns") t /= 1000;
       best = f[4]; gsub(/[()]/, "", best); unit = f[5]; lower = (unit ~ /^(ns|µs)/);
       x = ""; for (k = 1; k <= n; k++) if (f[k] ~ /^[0-9.]+x$/) { x = f[k]; sub(/x$/, "", x); break }
       print side "\t" name "\t" t "\t" x "\t" best "\t" lower }' $tmp/run >> $tmp/rows
  done
  i=$((i + 1))
done
med() { sort -g | awk '{v[NR] = $1} END {print v[int((NR + 1) / 2)]}'; }
col() { awk -F'\t' -v s=$1 -v n="$2" -v c=$3 '$1==s && $2==n {print $c}' $tmp/rows | med; }
cut -f2 $tmp/rows | awk '!seen[$0]++' | while IFS= read -r name; do
  lower=$(awk -F'\t' -v n="$name" '$2==n {print $6; exit}' $tmp/rows)
  echo "$name|$(col a "$name" 3)|$(col b "$name" 3)|$(col a "$name" 4)|$(col b "$name" 4)|$(col a "$name" 5)|$(col b "$name" 5)|$lower" |
  awk -F'|' '{ sb = $8 ? $6 / $7 : $7 / $6;
    printf "%-26s median µs A %7.1f B %7.1f speed B/A %.3f | vs scalar A %5.2fx B %5.2fx B/A %.3f | best A %6.1f B %6.1f speed B/A %.3f\n", $1, $2, $3, $2/$3, $4, $5, $5/$4, $6, $7, sb}'
done
echo "load average (1 min) per run: $(awk '{printf "%s%s ", $1, $2}' $tmp/loads)"
rm -rf $tmp
