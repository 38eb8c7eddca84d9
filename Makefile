# The two commands a new user needs: `make demo` and `make test`.
CARGO ?= cargo

.PHONY: demo test build

build:
	$(CARGO) build --release --bin rigkit

demo: build
	./target/release/rigkit demo --out out/demo

test:
	$(CARGO) test --workspace --release

# IK benchmark against ikpy (installs ikpy==4.2.1; runs rigkit's side in the same run).
.PHONY: bench-ik
bench-ik:
	python3 -m pip install -q -r reference/ikpy/requirements.txt
	python3 reference/ikpy/bench_ikpy.py
	$(CARGO) bench -p rigkit --bench ik
