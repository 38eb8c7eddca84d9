# The two commands a new user needs: `make demo` and `make test`.
CARGO ?= cargo

.PHONY: demo lint test build test-threejs test-python reference-collada fuzz-gltf test-gltf-validator test-expressive
# Motion matching and graphs (issue 18): database, search = brute force, inertialization,
# controller, graph and path by A*; then `rigkit motion` (graph, --onto, refusals).
.PHONY: test-motion


build:
	$(CARGO) build --release --bin rigkit

demo: build
	./target/release/rigkit demo --out out/demo

# Style CI keeps, the first step of `make test`: formatting, clippy on every crate and target
# with warnings as errors, the doc lint (missing_docs is a warning on rigkit and rigkit-physics,
# so -D warnings makes it an error too). Shares the release build's dependency metadata: warm,
# a few tens of seconds of checking the workspace crates (docs/bench/structure.md). Then that every
# cargo selection `make test` builds shares one feature set (else it rebuilds the tree, docs/ci.md).
lint:
	$(CARGO) fmt --all --check
	$(CARGO) clippy --workspace --all-targets --release -- -D warnings
	scripts/check_feature_pins.sh

# The quicker half of `lint`: formatting, and clippy -D warnings on the library crates only.
.PHONY: lint-core
lint-core:
	$(CARGO) fmt --all --check
	$(CARGO) clippy -p rigkit -p rigkit-physics -p rigkit-bench --lib --release -- -D warnings

# Everything CI checks (.ci/run: a clean clone, CI=true; keep it under 30 minutes, docs/ci.md).
# Each phase runs through `$(PHASE) NAME`, and the run ends with `TIME NAME SECONDS` lines (also
# in out/test-times.txt). test-viewer comes before the workspace tests: it builds viewer/dist,
# which rigkit-cli embeds, so the CLI is compiled once, with the viewer in it.
PHASE = scripts/phase_times.sh run
test: export RIGKIT_TIMES = $(CURDIR)/out/test-times.txt
test:
	@scripts/phase_times.sh start
	$(PHASE) lint $(MAKE) lint
	$(PHASE) test-viewer $(MAKE) test-viewer
	$(PHASE) workspace scripts/test_and_count_skips.sh out/test.log --workspace --release
	$(PHASE) test-threejs $(MAKE) test-threejs
	$(PHASE) test-threejs-fbx $(MAKE) test-threejs-fbx
	$(PHASE) test-python $(MAKE) test-python
	$(PHASE) test-gltf-validator $(MAKE) test-gltf-validator
	$(PHASE) test-expressive $(MAKE) test-expressive
	$(PHASE) test-batch $(MAKE) test-batch
	$(PHASE) lint-python $(MAKE) lint-python
	$(PHASE) lint-viewer $(MAKE) lint-viewer
	@scripts/phase_times.sh summary

# ruff over the Python package and its tests (pinned in requirements-lint.txt).
.PHONY: lint-python lint-viewer
lint-python:
	test -x $(VENV)/bin/python || python3 -m venv $(VENV)
	$(VENV)/bin/pip install -q -r crates/rigkit-python/requirements-lint.txt
	$(VENV)/bin/ruff check crates/rigkit-python

# ESLint over viewer/ (src and tests), then tsc --noEmit (which needs the wasm bindings).
lint-viewer: viewer-wasm viewer/node_modules/.package-lock.json
	npm run --prefix viewer lint

# The Python package, built by maturin into a project-local virtual environment, tested with
# pytest against numpy references, libigl and the CLI.
VENV ?= .venv
test-python: build
	test -x $(VENV)/bin/python || python3 -m venv $(VENV)
	$(VENV)/bin/pip install -q -r crates/rigkit-python/requirements-test.txt
	$(VENV)/bin/pip install -q ./crates/rigkit-python
	cd crates/rigkit-python/tests && ../../../$(VENV)/bin/python -m pytest -q

# rigkit's LBS against three.js on every glTF model of the data folder (reference/README.md);
# then three.js plays five `rigkit expressive` outputs, joints against `rigkit fk` (~10 s), and
# the crowd.glb of 100 animated knights (`rigkit crowd --character`), pelvis and ankles against
# rigkit's characters.csv (~4 s).
test-threejs: build
	npm ci --prefix reference/threejs --no-audit --no-fund
	node reference/threejs/compare.mjs
	node reference/threejs/expressive_compare.mjs
	node reference/threejs/crowd_compare.mjs 100

# FBX joint world positions against three.js's FBXLoader (reference/threejs/fbx_compare.mjs), at
# the key times where FBXLoader's resampled tracks are exact (docs/bench/fbx.md says why) (~8 s).
.PHONY: test-threejs-fbx
test-threejs-fbx: build
	npm ci --prefix reference/threejs --no-audit --no-fund
	node reference/threejs/fbx_compare.mjs

# Every glTF rigkit writes (each shared model exported as .glb and .gltf, and the retargeted
# characters) through the Khronos glTF-Validator (reference/gltf-validator); fails on any error.
VALIDATE_OUT ?= out/gltf-validator
DATA ?= ../shared/data
test-gltf-validator: build
	npm ci --prefix reference/gltf-validator --no-audit --no-fund
	rm -rf $(VALIDATE_OUT) && mkdir -p $(VALIDATE_OUT)
	for f in $(DATA)/gltf/*.glb $(DATA)/gltf/*.gltf; do \
		n=$$(basename $$f); n=$${n%.*}; \
		./target/release/rigkit convert $$f $(VALIDATE_OUT)/$$n.glb && \
		./target/release/rigkit convert $$f $(VALIDATE_OUT)/$$n.gltf || exit 1; \
	done
	./target/release/rigkit convert $(DATA)/bvh/cmu_09_01_run.bvh $(VALIDATE_OUT)/cmu_09_01_run.glb --scale 0.056
	for f in $(DATA)/collada/*.dae; do ./target/release/rigkit convert $$f $(VALIDATE_OUT)/$$(basename $$f .dae).glb || exit 1; done
	for f in $(DATA)/fbx/*.fbx; do ./target/release/rigkit convert $$f $(VALIDATE_OUT)/$$(basename $$f .fbx).glb || exit 1; done
	for m in cmu_07_01_walk_isaacgymenvs_fbx7400_binary cmu_09_11_run_isaacgymenvs_fbx7400_binary; do for c in KayKit_Knight CesiumMan; do \
		./target/release/rigkit retarget --motion $(DATA)/fbx/$$m.fbx --onto $(DATA)/gltf/$$c.glb \
			--out $(VALIDATE_OUT)/retarget_$${m}_$$c.glb --strip $(VALIDATE_OUT)/retarget_$${m}_$$c.png > /dev/null || exit 1; \
	done; done
	for m in cmu_131_01_start_walk_stop cmu_01_01_jumps_turn_around; do for c in KayKit_Knight CesiumMan; do \
		./target/release/rigkit retarget --motion $(DATA)/bvh/$$m.bvh --onto $(DATA)/gltf/$$c.glb \
			--out $(VALIDATE_OUT)/retarget_$${m}_$$c.glb --strip $(VALIDATE_OUT)/retarget_$${m}_$$c.png > /dev/null || exit 1; \
	done; done
	./target/release/rigkit expressive $(DATA)/gltf/Fox.glb --clip Walk --op jiggle --chain b_Tail01_012..b_Tail03_014 --out $(VALIDATE_OUT)/expressive_fox_jiggle.glb > /dev/null
	./target/release/rigkit expressive $(DATA)/gltf/KayKit_Knight.glb --clip Jump_Full_Short --op squash --joint hips --out $(VALIDATE_OUT)/expressive_knight_squash.glb > /dev/null
	./target/release/rigkit expressive $(DATA)/gltf/CesiumMan.glb --clip 0 --op retime --duration 3 --out $(VALIDATE_OUT)/expressive_cesium_retime.glb > /dev/null
	./target/release/rigkit expressive $(DATA)/bvh/cmu_01_01_jumps_turn_around.bvh --clip 0 --op cartoon --scale 0.056444 --out $(VALIDATE_OUT)/expressive_jump_cartoon.glb > /dev/null
	./target/release/rigkit physics ragdoll procedural --seconds 2 --push 300N@0.5s:front,0.2s --out $(VALIDATE_OUT)/physics_ragdoll.glb > /dev/null
	./target/release/rigkit physics walk --seconds 3 --push 350N@1s:back,0.2s --out $(VALIDATE_OUT)/physics_walk.glb > /dev/null
	./target/release/rigkit physics ragdoll $(DATA)/gltf/CesiumMan.glb --seconds 2 --out $(VALIDATE_OUT)/physics_cesiumman.glb > /dev/null
	for c in CesiumMan KayKit_Knight Fox RiggedFigure; do ./target/release/rigkit weights $(DATA)/gltf/$$c.glb --out $(VALIDATE_OUT)/weights_heat_$$c.glb > /dev/null || exit 1; done
	node reference/gltf-validator/validate.mjs $(VALIDATE_OUT)

# rigkit-physics: drop tests on every shared humanoid and the Fox, the MuJoCo comparison (reads
# reference/mujoco/results.json), pushes and descriptions.
.PHONY: test-physics reference-mujoco
test-physics:
	$(CARGO) test --release -p rigkit-physics

# Rewrites reference/mujoco/models (from this build's descriptions) and results.json (MuJoCo from
# PyPI in a /tmp venv).
reference-mujoco:
	test -x /tmp/rigkit-mujoco/bin/python || python3 -m venv /tmp/rigkit-mujoco
	/tmp/rigkit-mujoco/bin/pip install -q -r reference/mujoco/requirements.txt
	RIGKIT_WRITE_MUJOCO=1 $(CARGO) test --release -p rigkit-physics --test mujoco write_reference_models
	/tmp/rigkit-mujoco/bin/python reference/mujoco/physics_reference.py

# Regenerates reference/blender/heat_weights.json: Blender 5.0.1's Automatic Weights on the
# cylinder, three shared models and the demo's humanoid (bpy in a /tmp venv, ~374 MB download).
.PHONY: reference-heat-weights
reference-heat-weights: demo
	test -x /tmp/bpyenv/bin/python || (python3.11 -m venv /tmp/bpyenv && /tmp/bpyenv/bin/pip install -q -r reference/blender/requirements.txt scipy)
	cd reference/blender && /tmp/bpyenv/bin/python heat_weights.py heat_weights.json ../../$(DATA)/gltf/CesiumMan.glb \
		../../$(DATA)/gltf/RiggedFigure.glb ../../$(DATA)/gltf/Fox.glb ../../out/demo/humanoid.glb
# Regenerates reference/bvhio/positions.json (bvhio from PyPI, pinned in requirements.txt).
.PHONY: reference-bvh
reference-bvh:
	python3 -m venv out/venv-bvhio
	out/venv-bvhio/bin/pip install -q -r reference/bvhio/requirements.txt
	out/venv-bvhio/bin/python reference/bvhio/make_reference.py
# Regenerates reference/collada/*.json with pycollada + numpy (reference/collada/README.md).
reference-collada:
	python3 -m venv /tmp/rigkit-collada-ref
	/tmp/rigkit-collada-ref/bin/pip install -q -r reference/collada/requirements.txt
	/tmp/rigkit-collada-ref/bin/python reference/collada/make_reference.py $${RIGKIT_DATA:-../shared/data} reference/collada

# IK benchmark against ikpy (installs ikpy==4.2.1; runs rigkit's side in the same run).
.PHONY: bench-ik
bench-ik:
	python3 -m pip install -q -r reference/ikpy/requirements.txt
	python3 reference/ikpy/bench_ikpy.py
	$(CARGO) bench -p rigkit-bench --bench ik

# Animation layers: blend / full-character-frame timings (docs/bench/layers.md).
.PHONY: bench-layers
bench-layers:
	$(CARGO) bench -p rigkit-bench --bench layers

# Fuzz a parser for FUZZ_TIME seconds (stable toolchain via RUSTC_BOOTSTRAP), seeded from the
# shared files of its format: `make fuzz-gltf`, `make fuzz-bvh`, `make fuzz-collada`, `make fuzz-fbx`. Installs
# cargo-fuzz from crates.io when missing. Where clang is installed, ufbx's C (the FBX parser) is
# built by it with ASan and libFuzzer's coverage too; without clang only the Rust is instrumented.
# Release build (cargo-fuzz's default) with 16 codegen units instead of its 1, for a shorter build.
RIGKIT_DATA ?= ../shared/data
FUZZ_TIME ?= 600
FUZZ_BUILD ?= --codegen-units 16
# libFuzzer caps inputs at 1 MiB unless told: 2 MiB lets the 1.98 MB 11-stack FBX seed in whole.
FUZZ_ARGS ?= -rss_limit_mb=2048 -max_len=2097152
FUZZ_CC = $(if $(shell command -v clang),CC=clang CFLAGS="-fsanitize=address -fsanitize=fuzzer-no-link")
.PHONY: fuzz-gltf fuzz-bvh fuzz-collada fuzz-fbx
fuzz-gltf fuzz-bvh fuzz-collada fuzz-fbx: fuzz-%:
	command -v cargo-fuzz >/dev/null || $(CARGO) install cargo-fuzz --locked
	mkdir -p fuzz/corpus/$*
	cp -f $(RIGKIT_DATA)/$*/*.* fuzz/corpus/$*/
	cd fuzz && $(FUZZ_CC) RUSTC_BOOTSTRAP=1 $(CARGO) fuzz run $(FUZZ_BUILD) $* corpus/$* -- \
		-max_total_time=$(FUZZ_TIME) $(FUZZ_ARGS)
# Web viewer (viewer/README.md). The wasm-bindgen CLI must match the crate's `=0.2.130` pin; it is
# installed without --locked because its lock file pins a webpki-roots release the registry lacks.
WASM_BINDGEN_VERSION := 0.2.130
.PHONY: wasm-tools viewer-wasm viewer chromium test-viewer
wasm-tools:
	rustup target add wasm32-unknown-unknown
	wasm-bindgen --version 2>/dev/null | grep -qx "wasm-bindgen $(WASM_BINDGEN_VERSION)" \
		|| $(CARGO) install wasm-bindgen-cli --version $(WASM_BINDGEN_VERSION)

viewer-wasm: wasm-tools
	$(CARGO) build -p rigkit-wasm --target wasm32-unknown-unknown --profile wasm-release
	wasm-bindgen --target web --out-dir viewer/src/wasm target/wasm32-unknown-unknown/wasm-release/rigkit_wasm.wasm

# Builds viewer/dist, which the next `cargo build` of rigkit-cli embeds for `rigkit view`.
viewer: viewer-wasm viewer/node_modules/.package-lock.json
	npm run --prefix viewer build

# `npm ci` once per lock file (`make viewer` and `make lint-viewer` share it): npm writes
# node_modules/.package-lock.json last.
viewer/node_modules/.package-lock.json: viewer/package-lock.json viewer/package.json
	npm ci --prefix viewer --no-audit --no-fund

chromium:
	test -x /usr/bin/chromium || (apt-get update && apt-get install -y chromium)

# Browser tests (Playwright driving Debian's headless Chromium) against `rigkit view`; screenshots
# and WebAssembly timings land in viewer/test-artifacts/.
test-viewer: viewer chromium
	$(CARGO) build --release --bin rigkit
	node viewer/tests/viewer.test.mjs

# Expressive animation (issue 21): the operators' unit tests and their tests on real clips
# (cartoon filter on CMU 01_01, squash and stretch, spring chains, line of action), then the
# two commands on real files, twice, to check that the output is deterministic.
EXPRESSIVE_OUT ?= out/expressive
test-expressive: build
	$(CARGO) test --release -p rigkit --lib expressive
	$(CARGO) test --release -p rigkit --test integration -- expressive_cartoon:: expressive_squash:: expressive_spring:: expressive_line_of_action::
	rm -rf $(EXPRESSIVE_OUT) && mkdir -p $(EXPRESSIVE_OUT)
	for i in 1 2; do \
		./target/release/rigkit expressive $(DATA)/bvh/cmu_01_01_jumps_turn_around.bvh --clip 0 --op cartoon --scale 0.056444 \
			--out $(EXPRESSIVE_OUT)/jump_cartoon_$$i.bvh --plot $(EXPRESSIVE_OUT)/jump_cartoon.png --filmstrip $(EXPRESSIVE_OUT)/jump_strip.png > /dev/null || exit 1; \
		./target/release/rigkit expressive $(DATA)/gltf/Fox.glb --clip Walk --op jiggle --chain b_Tail01_012..b_Tail03_014 \
			--out $(EXPRESSIVE_OUT)/fox_jiggle_$$i.glb --joint b_Tail03_014 --plot $(EXPRESSIVE_OUT)/fox_tail.png --filmstrip $(EXPRESSIVE_OUT)/fox_strip.png > /dev/null || exit 1; \
	done
	cmp $(EXPRESSIVE_OUT)/jump_cartoon_1.bvh $(EXPRESSIVE_OUT)/jump_cartoon_2.bvh
	cmp $(EXPRESSIVE_OUT)/fox_jiggle_1.glb $(EXPRESSIVE_OUT)/fox_jiggle_2.glb
	RAYON_NUM_THREADS=1 ./target/release/rigkit expressive $(DATA)/gltf/Fox.glb --clip Walk --op jiggle --chain b_Tail01_012..b_Tail03_014 --out $(EXPRESSIVE_OUT)/fox_jiggle_t1.glb > /dev/null
	cmp $(EXPRESSIVE_OUT)/fox_jiggle_1.glb $(EXPRESSIVE_OUT)/fox_jiggle_t1.glb
	./target/release/rigkit expressive $(DATA)/bvh/cmu_01_01_jumps_turn_around.bvh --clip 0 --op arcs --joint RightHand --scale 0.056444 \
		--out $(EXPRESSIVE_OUT)/jump_arcs.glb --plot $(EXPRESSIVE_OUT)/jump_arcs.png > /dev/null
	echo '{"points": [[0.0, 1.0], [0.15, 1.3], [0.18, 1.6], [0.05, 1.9]]}' > $(EXPRESSIVE_OUT)/c_curve.json
	./target/release/rigkit pose $(DATA)/gltf/KayKit_Knight.glb --line-of-action $(EXPRESSIVE_OUT)/c_curve.json --view front --chain hips..head \
		--out $(EXPRESSIVE_OUT)/knight_pose.json --picture $(EXPRESSIVE_OUT)/knight_pose.png
	echo '{"points": [[0.005, 1.19], [0.144, 1.034], [0.195, 0.883], [0.124, 0.742], [-0.035, 0.606], [-0.193, 0.47], [-0.265, 0.328], [-0.213, 0.177], [-0.075, 0.021]]}' > $(EXPRESSIVE_OUT)/s_body.json
	./target/release/rigkit pose $(DATA)/gltf/CesiumMan.glb --line-of-action $(EXPRESSIVE_OUT)/s_body.json --view front \
		--out $(EXPRESSIVE_OUT)/cesium_body_pose.json --picture $(EXPRESSIVE_OUT)/cesium_body_pose.png

# Every shell line of README.md against the built binary and the real data (also part of the
# workspace tests that `make test` runs).
test-readme:
	$(CARGO) test --release -p rigkit-cli --test readme_commands -- --nocapture

test-motion:
	$(CARGO) test --release -p rigkit --test integration motion_
	$(CARGO) test --release -p rigkit-cli --test integration motion_cli::

# Batch processing (issue 26, docs/batch.md): rigkit.batch with the [dask,ray] extras installed
# into the project venv; local executor on a generated corpus (corrupt takes, resume after a
# kill, a killed worker), a Dask LocalCluster and a local Ray head (ray start on 127.0.0.1).
.PHONY: test-batch bench-batch
test-batch: build
	test -x $(VENV)/bin/python || python3 -m venv $(VENV)
	$(VENV)/bin/pip install -q -r crates/rigkit-python/requirements-test.txt
	$(VENV)/bin/pip install -q './crates/rigkit-python[batch,dask,ray]' 'pyarrow<18'
	$(VENV)/bin/pip install -q -r crates/rigkit-python/requirements-batch-test.txt
	# Token auth off for the whole process: Ray reads RAY_AUTH_MODE once, when it is imported.
	cd crates/rigkit-python/tests && RIGKIT_TEST_BATCH=1 RAY_AUTH_MODE=disabled ../../../$(VENV)/bin/python -m pytest -q test_batch.py

# The measurements of BENCHMARKS.md ("Batch processing"), under the shared timing lock (< 1 min).
bench-batch: build
	flock /tmp/rigkit-timing.lock $(VENV)/bin/python crates/rigkit-python/tests/bench_batch.py --takes 60
