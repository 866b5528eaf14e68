# Thin wrapper over CMake presets. `make demo` and `make test` do all set-up.
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
BUILD := build
# The build's own progress lines only, not make's "Entering directory" noise.
MAKEFLAGS += --no-print-directory

.PHONY: deps configure build demo test bench asan fuzz clean goldens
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

# One clang tree (build-asan) for the sanitizers and the fuzzers: the whole suite under
# AddressSanitizer + UBSan, except the 100 000-step run (slow under ASan) and the Bullet peer smoke
# (Bullet itself is not instrumented); Mesa's own process-lifetime allocations are suppressed
# (.ci/lsan.supp), ours are not. The same tree builds the libFuzzer targets.
asan: deps
	@bash .ci/install-deps fuzz
	cmake --preset asan >/dev/null && cmake --build build-asan -j $(JOBS) && cd build-asan && \
	  LSAN_OPTIONS=suppressions=$(CURDIR)/.ci/lsan.supp:print_suppressions=0 ctest --output-on-failure -j $(JOBS) -LE "long|peer"

# libFuzzer targets (in the asan tree), FUZZ_SECONDS each (default 60), two at a time; a finding fails.
FUZZ_SECONDS ?= 60
fuzz: deps
	@bash .ci/install-deps fuzz
	bash tests/fuzz/run.sh $(FUZZ_SECONDS)

# Re-render the golden images in screenshots/ (review them, then commit).
goldens: build
	SOFTCONTACT_UPDATE_GOLDENS=1 $(BUILD)/bin/render_tests --gtest_filter='Goldens.OsMesa*'

clean:
	rm -rf $(BUILD) build-asan
