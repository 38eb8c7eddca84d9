#!/usr/bin/env bash
# `cargo test` with every test's output shown, then the SKIP accounting of `make test`: a test
# that cannot run here (a CPU feature, RIGKIT_DATA) prints a line starting `SKIP:` and returns;
# this prints the test-result lines, every SKIP line and their count, so a skip is never a
# silent pass. Usage: scripts/test_and_count_skips.sh LOG [cargo test arguments...]
set -o pipefail
log=$1; shift
mkdir -p "$(dirname "$log")"
"${CARGO:-cargo}" test --no-fail-fast "$@" -- --show-output > "$log" 2>&1
status=$?
grep -E '^test result:' "$log" | awk '{p += $4; f += $6; i += $8} END {printf "tests: %d passed, %d failed, %d skipped\n", p, f, i}'
skips=$(grep -oE 'SKIP: .*' "$log" | sort | uniq -c)
if [ -n "$skips" ]; then
	echo "$skips"
	echo "skipped: $(grep -cE 'SKIP: ' "$log") SKIP lines ($(echo "$skips" | wc -l) distinct), see $log"
else
	echo "skipped: none"
fi
if [ $status -ne 0 ]; then
	grep -E '^(---- |test .* FAILED|failures:|error)' "$log" | head -40
	echo "cargo test failed (exit $status), full output in $log"
fi
exit $status
