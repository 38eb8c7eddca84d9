# The two commands a new user needs: `make demo` and `make test`.
CARGO ?= cargo

.PHONY: demo test build test-threejs test-gltf-validator

build:
	$(CARGO) build --release --bin rigkit

demo: build
	./target/release/rigkit demo --out out/demo

test:
	$(CARGO) test --workspace --release
	$(MAKE) test-threejs
	$(MAKE) test-gltf-validator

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
	node reference/gltf-validator/validate.mjs $(VALIDATE_OUT)
