# The two commands a new user needs: `make demo` and `make test`.
CARGO ?= cargo

.PHONY: demo test build fuzz-gltf

build:
	$(CARGO) build --release --bin rigkit

demo: build
	./target/release/rigkit demo --out out/demo

test:
	$(CARGO) test --workspace --release

# Fuzz the glTF loader for FUZZ_TIME seconds (stable toolchain via RUSTC_BOOTSTRAP), seeded from the
# shared models. Installs cargo-fuzz from crates.io when missing.
RIGKIT_DATA ?= ../shared/data
FUZZ_TIME ?= 600
fuzz-gltf:
	command -v cargo-fuzz >/dev/null || $(CARGO) install cargo-fuzz
	mkdir -p fuzz/corpus/gltf && cp -f $(RIGKIT_DATA)/gltf/* fuzz/corpus/gltf/
	cd fuzz && RUSTC_BOOTSTRAP=1 $(CARGO) fuzz run gltf corpus/gltf -- -max_total_time=$(FUZZ_TIME)
