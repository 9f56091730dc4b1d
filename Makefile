# vantage - the two set-up commands are `make demo` and `make test`.
BUILD_DIR ?= build
ASAN_DIR  ?= build-asan
FUZZ_DIR  ?= build-fuzz
# make fuzz: seconds per target (scripts/fuzz long).
FUZZ_TIME ?= 300
JOBS      ?= 2
CMAKE_FLAGS ?=

.PHONY: all deps configure build test test-unit test-integration test-asan fuzz fuzz-smoke demo bench soak format format-check clean

all: build

deps:
	scripts/install-deps

$(BUILD_DIR)/build.ninja:
	cmake -S . -B $(BUILD_DIR) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo $(CMAKE_FLAGS)

configure: deps $(BUILD_DIR)/build.ninja

build: configure
	cmake --build $(BUILD_DIR) -j $(JOBS)

# All tests, the fuzz smoke (scripts/fuzz smoke: a clang build in
# $(FUZZ_DIR), 10,000 inputs per parser), then format-check; fails if any
# fails. Each step runs even when an earlier one failed, so one run shows
# all.
test: build
	rc=0; (cd $(BUILD_DIR) && ctest -j $(JOBS) --output-on-failure --timeout 600) || rc=1; \
	  FUZZ_DIR=$(FUZZ_DIR) FUZZ_JOBS=$(JOBS) scripts/fuzz smoke || rc=1; \
	  scripts/format-check || rc=1; exit $$rc

fuzz-smoke: deps
	FUZZ_DIR=$(FUZZ_DIR) FUZZ_JOBS=$(JOBS) scripts/fuzz smoke

# Every fuzz target (also the request validators the smoke leaves out:
# UploadScene's needs the protos built with clang, SubmitJob's the job-kind
# registry and every pipeline) for FUZZ_TIME seconds each, JOBS targets at
# a time; the corpora grow in $(FUZZ_DIR)/corpus between runs.
fuzz: deps
	FUZZ_DIR=$(FUZZ_DIR) FUZZ_JOBS=$(JOBS) FUZZ_TIME=$(FUZZ_TIME) scripts/fuzz long

test-unit: build
	cd $(BUILD_DIR) && ctest -j $(JOBS) --output-on-failure -L unit

test-integration: build
	cd $(BUILD_DIR) && ctest -j $(JOBS) --output-on-failure -L integration

# AddressSanitizer + UndefinedBehaviorSanitizer build of everything, then
# every test.
test-asan: deps
	cmake -S . -B $(ASAN_DIR) -G Ninja -DCMAKE_BUILD_TYPE=Debug -DVANTAGE_SANITIZE=ON
	cmake --build $(ASAN_DIR) -j $(JOBS)
	cd $(ASAN_DIR) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
	  LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  ctest -j $(JOBS) --output-on-failure --timeout 1500

demo: build
	scripts/demo.sh $(BUILD_DIR)

bench: build
	scripts/bench.sh $(BUILD_DIR)

# The kill -9 crash loop, 1,000 iterations (ITERATIONS=...; 1.4-3 s each on
# a shared 2-core machine, so 25-50 min);
# not part of `make test`, which runs 20.
soak: configure
	cmake --build $(BUILD_DIR) -j $(JOBS) --target ops_test vantaged
	ITERATIONS=$${ITERATIONS:-1000} scripts/soak $(BUILD_DIR)

format:
	clang-format -i $$(git ls-files '*.h' '*.cc')

# Read-only: fails, naming the files, if clang-format would change any.
format-check:
	scripts/format-check

clean:
	rm -rf $(BUILD_DIR) $(ASAN_DIR) $(FUZZ_DIR) out
