#!/usr/bin/env bash
# Byte-for-byte comparison of two rigkit binaries' outputs (issue 17: every restructuring step keeps
# every output identical). Usage: docs/bench/byte_identical.sh BASE_BIN NEW_BIN [DATA]
#   rigkit crowd  CSV + JSON for every scenario (its own model), 1 and 2 threads, small agent counts
#   rigkit skin   JSON for every shared glTF model (rest pose, and clip 0 with lbs and dqs)
#   rigkit retarget GLBs for two motions onto two characters
#   rigkit convert glTF/BVH/Collada to .glb, .gltf and .bvh
# Exits 1 on the first difference set (all are listed). Not a timing run: no lock needed.
set -u
BASE=$(realpath "$1"); NEW=$(realpath "$2"); DATA=$(realpath "${3:-${RIGKIT_DATA:-../shared/data}}")
OUT=$(mktemp -d /tmp/rigkit-bytes.XXXXXX)
trap 'rm -rf "$OUT"' EXIT
fail=0; runs=0

# run NAME ARGS... : runs both binaries with {OUT} replaced by each side's directory, compares trees
run() {
	local name=$1; shift
	for side in base new; do
		local bin=$BASE; [ $side = new ] && bin=$NEW
		# Both sides write into the same directory (paths appear in what they print), moved after.
		local dir=$OUT/work; rm -rf "$dir"; mkdir -p "$dir" "$OUT/$side"
		local args=(); for a in "$@"; do args+=("${a//\{OUT\}/$dir}"); done
		"$bin" "${args[@]}" > "$dir/stdout.txt" 2> "$dir/stderr.txt"; echo $? > "$dir/status.txt"
		# Timings are the only lines allowed to differ: they are masked in text and JSON output.
		local t; for t in "$dir"/*.txt "$dir"/*.json; do
			[ -f "$t" ] && sed -E -i -e 's/("[a-z_]*second[a-z_]*": )[0-9.e+-]+/\1TIME/' \
				-e 's/[0-9.]+ (µs|ms|ns|s) per frame/TIME per frame/' "$t"
		done
		mv "$dir" "$OUT/$side/$name"
	done
	runs=$((runs + 1))
	local st; st=$(cat "$OUT/new/$name/status.txt")
	[ "$st" = 0 ] || echo "note: $name exits $st: $(head -c 160 "$OUT/new/$name/stderr.txt")"
	# PNGs are pictures of the same data; compare them too (plotters is deterministic).
	if ! diff -r "$OUT/base/$name" "$OUT/new/$name" > /dev/null; then
		echo "DIFF: $name"; diff -rq "$OUT/base/$name" "$OUT/new/$name" | sed 's/^/    /'; fail=1
	fi
}

for s in circle blocks corridor bottleneck flock swarm jam; do
	for t in 1 2; do
		run "crowd_${s}_t$t" crowd --scenario $s --agents 40 --steps 150 --threads $t --seed 3 --out {OUT}
	done
done
for s in circle corridor; do
	for m in orca boids forces; do
		run "crowd_${s}_${m}" crowd --scenario $s --model $m --agents 30 --steps 100 --out {OUT}
	done
done

for f in "$DATA"/gltf/*.glb "$DATA"/gltf/*.gltf; do
	n=$(basename "$f"); n=${n%.*}
	run "skin_${n}_rest" skin "$f" --out {OUT}/s.json
	for m in lbs dqs rigid; do
		run "skin_${n}_clip0_$m" skin "$f" --clip 0 --method $m --out {OUT}/s.json
	done
	run "convert_${n}_glb" convert "$f" {OUT}/c.glb
	run "convert_${n}_gltf" convert "$f" {OUT}/c.gltf
	run "convert_${n}_bvh" convert "$f" {OUT}/c.bvh
done
run skin_bvh_run skin "$DATA/bvh/cmu_09_01_run.bvh" --clip 0 --out {OUT}/s.json
run convert_bvh_glb convert "$DATA/bvh/cmu_09_01_run.bvh" {OUT}/c.glb --scale 0.056
run convert_bvh_bvh convert "$DATA/bvh/cmu_09_01_run.bvh" {OUT}/c.bvh
for f in "$DATA"/collada/*.dae; do
	run "convert_$(basename "$f" .dae)" convert "$f" {OUT}/c.glb
done

for m in cmu_131_01_start_walk_stop cmu_01_01_jumps_turn_around; do
	for c in KayKit_Knight CesiumMan; do
		run "retarget_${m}_$c" retarget --motion "$DATA/bvh/$m.bvh" --onto "$DATA/gltf/$c.glb" \
			--out {OUT}/r.glb --strip {OUT}/r.png
	done
done
run retarget_glb_source retarget --motion "$DATA/gltf/CesiumMan.glb" --onto "$DATA/gltf/KayKit_Knight.glb" --out {OUT}/r.glb

if [ $fail = 0 ]; then echo "byte_identical: $runs runs, all outputs identical"; else echo "byte_identical: DIFFERENCES (of $runs runs)"; fi
exit $fail
