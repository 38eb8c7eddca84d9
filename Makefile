# The two commands a new user needs: `make demo` and `make test`.
CARGO ?= cargo

.PHONY: demo test build

build:
	$(CARGO) build --release --bin rigkit

demo: build
	./target/release/rigkit demo --out out/demo

test:
	$(CARGO) test --workspace --release
