#!/usr/bin/env bash
# Prints every dependency whose features differ between `cargo test --workspace` and one of the
# narrower selections `make test` (and maturin) builds; each such difference rebuilds that crate
# and everything above it. Fix one by adding the printed features to crates/workspace-hack.
# Exits 1 when a difference is found. Reads Cargo.lock only (cargo tree, no build), ~2 s.
set -euo pipefail
cd "$(dirname "$0")/.."
export LC_ALL=C
host=$(rustc -vV | sed -n 's/^host: //p')
tree() {
	"${CARGO:-cargo}" tree "$@" --target "$host" -f '{p} [{f}]' --prefix none \
		| sed -E 's/ \(\*\)//; s/ \(proc-macro\)//; s/ \([/][^)]*\)//' | awk 'NF {print $1"@"$2, $3}' | sort -u
}
all=$(tree --workspace -e normal,build,dev)
fail=0
check() { # NAME ARGS...
	local name=$1; shift
	local diff
	diff=$(join <(echo "$all") <(tree "$@") | awk '$2 != $3 {print "    " $1 ": workspace " $2 ", here " $3}' \
		| grep -v -E '^    (pyo3|pyo3-ffi|pyo3-build-config|rigkit-python)@' || true)
	if [ -n "$diff" ]; then
		echo "feature pins: $name differs from the workspace build:"; echo "$diff"; fail=1
	fi
}
check "cargo build --bin rigkit (-p rigkit-cli)" -p rigkit-cli -e normal,build
check "maturin (-p rigkit-python)" -p rigkit-python --features extension-module -e normal,build
check "cargo test -p rigkit" -p rigkit -e normal,build,dev
check "cargo test -p rigkit-physics" -p rigkit-physics -e normal,build,dev
check "cargo test -p rigkit-cli" -p rigkit-cli -e normal,build,dev
[ $fail = 0 ] && echo "feature pins: every selection shares the workspace build's features"
exit $fail
