# The two commands a new user needs: `make demo` and `make test`.
CARGO ?= cargo

.PHONY: demo test build test-threejs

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
