# A thin layer over CMake for people. `make demo` runs the main job on the built-in scene,
# `make test` builds and runs every test, `make bench` builds and runs the benchmarks.
BUILD ?= build
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
CMAKE_FLAGS ?=

.PHONY: all deps configure build demo test bench asan fuzz clean install

all: build

deps:
	@bash scripts/deps.sh

$(BUILD)/CMakeCache.txt: | deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo $(CMAKE_FLAGS)

configure: $(BUILD)/CMakeCache.txt

build: deps configure
	cmake --build $(BUILD) -j $(JOBS)

demo: build
	@mkdir -p out
	./$(BUILD)/marey demo -o out

test: build
	ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS)

bench: deps configure
	cmake --build $(BUILD) -j $(JOBS) --target marey-bench
	./$(BUILD)/marey-bench all

asan: deps
	cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DMAREY_SANITIZE=ON $(CMAKE_FLAGS)
	cmake --build build-asan -j $(JOBS)
	ctest --test-dir build-asan --output-on-failure -j $(JOBS)

# Long fuzzing runs: make fuzz [FUZZ_TARGET=gltf] [FUZZ_SECONDS=1800] (scripts/fuzz.sh).
fuzz: deps
	bash scripts/fuzz.sh $(or $(FUZZ_TARGET),all) $(or $(FUZZ_SECONDS),1800)

install: build
	cmake --install $(BUILD)

clean:
	rm -rf $(BUILD) build-asan out
