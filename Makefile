# stereocell: top-level wrapper around CMake.
#   make deps   install the Debian 12 packages the project needs (if missing)
#   make        Release build into build/ (CLI at build/stereocell)
#   make test   deps + build + every test (ctest)
#   make demo   deps + build + the main job (synthetic rig, known answers)
#   make tutorial  the calibration tutorial on the real top-down rig
#   make bench  benchmarks (never part of make test)
#   make test-asan  deps + an ASan + UBSan build in build-asan/ + every test
#   make fuzz   libFuzzer targets (clang, ASan + UBSan) in build-fuzz/, each
#               run FUZZ_SECONDS (60) from the seeds under tests/fuzz/
#   make format clang-format every C++ file in place
#   make flags-doc  docs/FLAGS.md from the built CLI (a test compares them)

BUILD_DIR ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=

FUZZ_SECONDS ?= 60

.PHONY: all build deps test test-asan demo tutorial bench fuzz format flags-doc configure clean

all: build

deps:
	@bash scripts/deps.sh

$(BUILD_DIR)/CMakeCache.txt:
	cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)

configure: $(BUILD_DIR)/CMakeCache.txt

build: configure
	cmake --build $(BUILD_DIR) -j $(JOBS)

test: deps
	$(MAKE) build
	cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

demo: deps
	$(MAKE) build
	$(BUILD_DIR)/stereocell demo -o out/demo

tutorial: deps
	$(MAKE) build
	bash scripts/demo.sh $(BUILD_DIR)/stereocell $(BUILD_DIR)/tutorial

bench: deps
	$(MAKE) build
	bash scripts/bench.sh $(BUILD_DIR)

# The sanitizer build is configured for build speed: -O1 with line tables
# only (-g1: file and line in every report) halves its compile time against
# -O2 -g; the benchmarks are compiled by the Release build only.
test-asan: deps
	cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
	  -DSTEREOCELL_ENABLE_ASAN=ON -DSTEREOCELL_BUILD_BENCH=OFF \
	  -DSTEREOCELL_BUILD_PYTHON=OFF
	cmake --build build-asan -j $(JOBS)
	cd build-asan && ASAN_OPTIONS=detect_leaks=0 \
	  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
	  ctest --output-on-failure -j $(JOBS)

fuzz: deps
	cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DCMAKE_CXX_COMPILER=clang++ -DSTEREOCELL_FUZZ=ON \
	  -DSTEREOCELL_BUILD_TESTS=OFF -DSTEREOCELL_BUILD_BENCH=OFF \
	  -DSTEREOCELL_BUILD_PYTHON=OFF
	cmake --build build-fuzz -j $(JOBS) --target fuzz_all
	bash scripts/fuzz.sh build-fuzz $(FUZZ_SECONDS)

format:
	find src apps tests bench -name '*.h' -o -name '*.cc' | xargs clang-format -i

flags-doc: build
	$(BUILD_DIR)/stereocell flags --format markdown > docs/FLAGS.md.tmp
	mv docs/FLAGS.md.tmp docs/FLAGS.md

clean:
	rm -rf $(BUILD_DIR)
