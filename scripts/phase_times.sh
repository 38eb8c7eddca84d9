#!/usr/bin/env bash
# Per-phase wall times of `make test`, so that a CI log shows where the time went (docs/ci.md).
#   scripts/phase_times.sh start              forget earlier phases, note the start time
#   scripts/phase_times.sh run PHASE CMD...   run CMD, note `TIME PHASE SECONDS` and
#                                             `DISK PHASE FREE_MB CHECKOUT_MB`, keep CMD's status
#   scripts/phase_times.sh note PHASE SECONDS note a sub-phase measured by the caller
#   scripts/phase_times.sh summary            print every TIME line, the total and the untimed rest
# The notes live in $RIGKIT_TIMES (default out/test-times.txt). A failing phase prints the summary
# so far (the failed phase marked FAILED) before make stops. DISK lines give the free space of
# the file system and the size of the checkout (target/, .venv, node_modules: what the run wrote
# there); `start` warns when less than $RIGKIT_DISK_WARN_MB is free (default 10000), since a cold
# run needs about $need_gb GB (docs/ci.md: a CI run once failed on `No space left on device`).
set -u
times=${RIGKIT_TIMES:-out/test-times.txt}
mkdir -p "$(dirname "$times")"
now() { date +%s.%N; }
need_gb=5
free_mb() { df -Pm . | awk 'NR == 2 { print $4 }'; }
checkout_mb() { du -sm . 2>/dev/null | awk '{ print $1 }'; }
summary() {
	[ -f "$times" ] || { echo "TIME: no phases noted in $times"; return; }
	local start; start=$(sed -n 's/^START //p' "$times" | tail -1)
	echo "---- time per phase (seconds, wall clock; sub-phases indented) ----"
	grep '^TIME ' "$times" | awk '{ if ($2 ~ /:/) printf "  "; print }'
	grep '^DISK ' "$times" | awk '{ printf "DISK %s: %s MB free, checkout %s MB\n", $2, $3, $4 }'
	awk -v end="$(now)" -v start="${start:-0}" '
		/^TIME / && $2 !~ /:/ { timed += $3 }
		END { if (start > 0) { total = end - start; printf "TIME total %.0f\nTIME untimed %.0f\n", total, total - timed } }' "$times"
}
case "${1:-}" in
start)
	echo "START $(now)" > "$times"
	free=$(free_mb)
	echo "DISK start $free $(checkout_mb)" >> "$times"
	echo "DISK start: $free MB free"
	if [ "$free" -lt "${RIGKIT_DISK_WARN_MB:-10000}" ]; then
		echo "WARNING: only $free MB free; a cold \`make test\` needs about $need_gb GB (docs/ci.md)"
	fi ;;
run)
	phase=$2; shift 2
	t0=$(now)
	"$@"; status=$?
	t1=$(now)
	awk -v p="$phase" -v a="$t0" -v b="$t1" -v s=$status \
		'BEGIN { printf "TIME %s %.0f%s\n", p, b - a, (s ? " FAILED" : "") }' | tee -a "$times"
	echo "DISK $phase $(free_mb) $(checkout_mb)" >> "$times"
	[ $status = 0 ] || summary
	exit $status ;;
note)
	printf 'TIME %s %.0f\n' "$2" "$3" | tee -a "$times" ;;
summary)
	summary ;;
*)
	echo "usage: $0 start | run PHASE CMD... | note PHASE SECONDS | summary" >&2; exit 2 ;;
esac
