# The two commands a new user needs: `make demo` and `make test`.
CARGO ?= cargo

.PHONY: demo test build

build:
	$(CARGO) build --release --bin rigkit

demo: build
	./target/release/rigkit demo --out out/demo

test:
	$(CARGO) test --workspace --release

# Animation layers: blend / full-character-frame timings (docs/bench/layers.md).
.PHONY: bench-layers
bench-layers:
	$(CARGO) bench -p rigkit --bench layers
