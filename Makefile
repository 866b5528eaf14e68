# Thin wrapper over CMake presets. `make demo` and `make test` do all set-up.
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
BUILD := build

.PHONY: deps configure build demo test bench asan clean goldens
deps:
	@bash .ci/install-deps

configure: deps
	@cmake --preset default >/dev/null

build: configure
	@cmake --build $(BUILD) -j $(JOBS)

demo: build
	$(BUILD)/bin/softcontact demo --out out/demo

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

bench: build
	@bash bench/run.sh $(BUILD)

asan: deps
	cmake --preset asan >/dev/null && cmake --build build-asan -j $(JOBS) && cd build-asan && ctest --output-on-failure -j $(JOBS)

clean:
	rm -rf $(BUILD) build-asan
