# The two commands (README.md): `make demo` and `make test`. Both install
# what is missing (scripts/install-deps), configure and build first.
BUILD ?= build
ASAN_BUILD ?= build-asan
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=

.PHONY: all deps build demo test test-asan bench bench-peer bench-scale bench-aa clean

all: build

deps:
	@bash scripts/install-deps

$(BUILD)/CMakeCache.txt: | deps
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)

build: deps $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j $(JOBS)

demo: build
	./$(BUILD)/catmull render --output demo.png
	@echo "wrote demo.png"

test: build
	ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS)

# AddressSanitizer + UBSan over the whole suite (the peer tests are skipped
# there: Mesa's driver is not built with the sanitizers).
test-asan: deps
	cmake -S . -B $(ASAN_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DCATMULL_SANITIZE=address,undefined -DCATMULL_ASAN_BUILD=ON -DCATMULL_BUILD_BENCH=OFF $(CMAKE_FLAGS)
	cmake --build $(ASAN_BUILD) -j $(JOBS)
	ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  ctest --test-dir $(ASAN_BUILD) --output-on-failure -j $(JOBS) -LE "peer|slow"

# catmull against OpenGL on Mesa's llvmpipe, same scenes, camera and shading
# (docs/PERFORMANCE.md). Its own build folder, without the tests; extra
# flags for the program in BENCH_ARGS (e.g. BENCH_ARGS="--scenes engine").
BENCH_BUILD ?= build-bench
BENCH_ARGS ?=
bench-peer: deps
	cmake -S . -B $(BENCH_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release -DCATMULL_BUILD_TESTS=OFF $(CMAKE_FLAGS)
	cmake --build $(BENCH_BUILD) -j $(JOBS) --target catmull_peer_bench
	./$(BENCH_BUILD)/bench/catmull_peer_bench $(BENCH_ARGS)

# Render time against triangle count: one mesh of 1M, 2M, 5M and 10M
# triangles at 1920x1080 (layers of 4x4-pixel grid cells: triangles keep
# their size), then a least-squares linear fit (docs/PERFORMANCE.md). Same
# build folder; flags in BENCH_ARGS (e.g. BENCH_ARGS="--mesh sphere --path reference").
bench-scale: deps
	cmake -S . -B $(BENCH_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release -DCATMULL_BUILD_TESTS=OFF $(CMAKE_FLAGS)
	cmake --build $(BENCH_BUILD) -j $(JOBS) --target catmull_scale_bench
	./$(BENCH_BUILD)/bench/catmull_scale_bench $(BENCH_ARGS)

# Anti-aliasing quality against cost: the built-in scene at 1920x1080 in 1x,
# MSAA 2x/4x/8x and SSAA 4x, each against 16x SSAA on the edge pixels, with
# frame times and shader invocations (bench/aa_bench.cpp). Same build
# folder; flags in BENCH_ARGS (e.g. BENCH_ARGS="--frames 3 --out aa-images").
bench-aa: deps
	cmake -S . -B $(BENCH_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release -DCATMULL_BUILD_TESTS=OFF $(CMAKE_FLAGS)
	cmake --build $(BENCH_BUILD) -j $(JOBS) --target catmull_aa_bench
	./$(BENCH_BUILD)/bench/catmull_aa_bench $(BENCH_ARGS)

clean:
	rm -rf $(BUILD) $(ASAN_BUILD) $(BENCH_BUILD)
