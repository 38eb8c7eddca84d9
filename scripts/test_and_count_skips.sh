#!/usr/bin/env bash
# `cargo test` with every test's output shown, then the SKIP accounting of `make test`: a test
# that cannot run here (a CPU feature, RIGKIT_DATA) prints a line starting `SKIP:` and returns;
# this prints the test-result lines, every SKIP line and their count, so a skip is never a
# silent pass. Compiling and running are timed apart (`TIME workspace:build`, `:run`, and the
# slowest test binaries, through scripts/phase_times.sh). Usage:
# scripts/test_and_count_skips.sh LOG [cargo test arguments...]
set -o pipefail
log=$1; shift
mkdir -p "$(dirname "$log")"
times=$(dirname "$0")/phase_times.sh
t0=$(date +%s.%N)
"${CARGO:-cargo}" test --no-run "$@" > "$log" 2>&1
build_status=$?
t1=$(date +%s.%N)
# The tests' scratch folders (std::env::temp_dir) go to one folder of this run, removed when the
# run passes and kept, with a line saying where, when it fails (they were ~75 MB a run in /tmp).
scratch=$(mktemp -d "${TMPDIR:-/tmp}/rigkit-tests.XXXXXX")
TMPDIR=$scratch "${CARGO:-cargo}" test --no-fail-fast "$@" -- --show-output >> "$log" 2>&1
status=$?
t2=$(date +%s.%N)
[ $status -ne 0 ] || status=$build_status
"$times" note workspace:build "$(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }')"
"$times" note workspace:run "$(awk -v a="$t1" -v b="$t2" 'BEGIN { print b - a }')"
# The slowest test binaries (cargo prints `Running SOURCE (BINARY)`, libtest `finished in S`).
awk '/^ +(Running|Doc-tests) / { name = $0; sub(/^ +/, "", name); sub(/ \(.*$/, "", name); gsub(/ /, "_", name) }
	/^test result:/ { for (i = 1; i < NF; i++) if ($i == "in") { s = $(i + 1); sub(/s$/, "", s); print s, name } }' "$log" \
	| sort -rn | head -5 | while read -r s name; do "$times" note "workspace:run:$name" "$s"; done
grep -E '^test result:' "$log" | awk '{p += $4; f += $6; i += $8} END {printf "tests: %d passed, %d failed, %d skipped\n", p, f, i}'
skips=$(grep -oE 'SKIP: .*' "$log" | sort | uniq -c)
if [ -n "$skips" ]; then
	echo "$skips"
	echo "skipped: $(grep -cE 'SKIP: ' "$log") SKIP lines ($(echo "$skips" | wc -l) distinct), see $log"
else
	echo "skipped: none"
fi
if [ $status -eq 0 ]; then
	rm -rf "$scratch"
else
	echo "the tests' scratch folders are kept in $scratch"
fi
if [ $status -ne 0 ]; then
	grep -E '^(---- |test .* FAILED|failures:|error)' "$log" | head -40
	echo "cargo test failed (exit $status), full output in $log"
fi
exit $status
