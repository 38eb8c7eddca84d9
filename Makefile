# The two commands a new user needs: `make demo` and `make test`.
CARGO ?= cargo

.PHONY: demo lint test build test-threejs test-python reference-collada fuzz-gltf test-gltf-validator

build:
	$(CARGO) build --release --bin rigkit

demo: build
	./target/release/rigkit demo --out out/demo

# Style CI keeps: formatting, clippy on every target with warnings as errors, the doc lint
# (missing_docs is a warning, so -D warnings makes it an error too). Not yet a prerequisite of
# `test`: the library is clippy-clean, the other crates and all targets are not verified yet.
lint:
	$(CARGO) fmt --all --check
	$(CARGO) clippy --workspace --all-targets --release -- -D warnings

test:
	scripts/test_and_count_skips.sh out/test.log --workspace --release
	$(MAKE) test-threejs
	$(MAKE) test-python
	$(MAKE) test-gltf-validator
	$(MAKE) test-viewer
	$(MAKE) lint-python
	$(MAKE) lint-viewer

# ruff over the Python package and its tests (pinned in requirements-lint.txt).
.PHONY: lint-python lint-viewer
lint-python:
	test -x $(VENV)/bin/python || python3 -m venv $(VENV)
	$(VENV)/bin/pip install -q -r crates/rigkit-python/requirements-lint.txt
	$(VENV)/bin/ruff check crates/rigkit-python

# ESLint over viewer/ (src and tests), then tsc --noEmit (which needs the wasm bindings).
lint-viewer: viewer-wasm
	npm ci --prefix viewer --no-audit --no-fund
	npm run --prefix viewer lint

# The Python package, built by maturin into a project-local virtual environment, tested with
# pytest against numpy references, libigl and the CLI.
VENV ?= .venv
test-python: build
	test -x $(VENV)/bin/python || python3 -m venv $(VENV)
	$(VENV)/bin/pip install -q -r crates/rigkit-python/requirements-test.txt
	$(VENV)/bin/pip install -q ./crates/rigkit-python
	cd crates/rigkit-python/tests && ../../../$(VENV)/bin/python -m pytest -q

# rigkit's LBS against three.js on every glTF model of the data folder (reference/README.md).
test-threejs: build
	npm ci --prefix reference/threejs --no-audit --no-fund
	node reference/threejs/compare.mjs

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
	for m in cmu_131_01_start_walk_stop cmu_01_01_jumps_turn_around; do for c in KayKit_Knight CesiumMan; do \
		./target/release/rigkit retarget --motion $(DATA)/bvh/$$m.bvh --onto $(DATA)/gltf/$$c.glb \
			--out $(VALIDATE_OUT)/retarget_$${m}_$$c.glb --strip $(VALIDATE_OUT)/retarget_$${m}_$$c.png > /dev/null || exit 1; \
	done; done
	node reference/gltf-validator/validate.mjs $(VALIDATE_OUT)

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
# shared files of its format: `make fuzz-gltf`, `make fuzz-bvh`, `make fuzz-collada`. Installs
# cargo-fuzz from crates.io when missing.
RIGKIT_DATA ?= ../shared/data
FUZZ_TIME ?= 600
.PHONY: fuzz-gltf fuzz-bvh fuzz-collada
fuzz-gltf fuzz-bvh fuzz-collada: fuzz-%:
	command -v cargo-fuzz >/dev/null || $(CARGO) install cargo-fuzz
	mkdir -p fuzz/corpus/$*
	cp -f $(RIGKIT_DATA)/$*/*.* fuzz/corpus/$*/
	cd fuzz && RUSTC_BOOTSTRAP=1 $(CARGO) fuzz run $* corpus/$* -- -max_total_time=$(FUZZ_TIME)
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
viewer: viewer-wasm
	npm ci --prefix viewer --no-audit --no-fund
	npm run --prefix viewer build

chromium:
	test -x /usr/bin/chromium || (apt-get update && apt-get install -y chromium)

# Browser tests (Playwright driving Debian's headless Chromium) against `rigkit view`; screenshots
# and WebAssembly timings land in viewer/test-artifacts/.
test-viewer: viewer chromium
	$(CARGO) build --release --bin rigkit
	node viewer/tests/viewer.test.mjs
