# The two commands a new user needs: `make demo` and `make test`.
CARGO ?= cargo

.PHONY: demo test build

build:
	$(CARGO) build --release --bin rigkit

demo: build
	./target/release/rigkit demo --out out/demo

test:
	$(CARGO) test --workspace --release

# Regenerates reference/bvhio/positions.json (bvhio from PyPI, pinned in requirements.txt).
.PHONY: reference-bvh
reference-bvh:
	python3 -m venv out/venv-bvhio
	out/venv-bvhio/bin/pip install -q -r reference/bvhio/requirements.txt
	out/venv-bvhio/bin/python reference/bvhio/make_reference.py
