# The two commands a new user needs: `make demo` and `make test`.
CARGO ?= cargo

.PHONY: demo test build test-threejs reference-collada

build:
	$(CARGO) build --release --bin rigkit

demo: build
	./target/release/rigkit demo --out out/demo

test:
	$(CARGO) test --workspace --release
	$(MAKE) test-threejs

# rigkit's LBS against three.js on every glTF model of the data folder (reference/README.md).
test-threejs: build
	npm ci --prefix reference/threejs --no-audit --no-fund
	node reference/threejs/compare.mjs

# Regenerates reference/collada/*.json with pycollada + numpy (reference/collada/README.md).
reference-collada:
	python3 -m venv /tmp/rigkit-collada-ref
	/tmp/rigkit-collada-ref/bin/pip install -q -r reference/collada/requirements.txt
	/tmp/rigkit-collada-ref/bin/python reference/collada/make_reference.py $${RIGKIT_DATA:-../shared/data} reference/collada
