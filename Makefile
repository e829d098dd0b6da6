# A thin layer over CMake for people. `make demo` runs the main job on the built-in scene,
# `make test` builds and runs every test, `make bench` builds and runs the benchmarks.
BUILD ?= build
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
CMAKE_FLAGS ?=

.PHONY: all deps configure build demo test bench asan fuzz clean install web web-bench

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

# The WebAssembly build: build-web/marey.js + marey.wasm (and the page), with Debian's
# emscripten, offline (docs/web.md). Its JavaScript tools need Debian's node modules.
WEB_BUILD ?= build-web
WEB_ENV = NODE_PATH=$(if $(NODE_PATH),$(NODE_PATH):)/usr/share/nodejs
web:
	@command -v emcc >/dev/null 2>&1 || { echo "make web: emcc not found; install emscripten" \
	  "(Debian: sudo apt-get install emscripten) or put emcc on PATH" >&2; exit 1; }
	@command -v emcmake >/dev/null 2>&1 || { echo "make web: emcmake not found (it comes with emscripten)" >&2; exit 1; }
	$(WEB_ENV) emcmake cmake -S . -B $(WEB_BUILD) -DCMAKE_BUILD_TYPE=Release $(WEB_CMAKE_FLAGS) >/dev/null
	$(WEB_ENV) cmake --build $(WEB_BUILD) -j $(JOBS)

# marey-bench's sample and skin cases in wasm (Node) beside the native ones, one run.
web-bench: web configure
	$(WEB_ENV) cmake --build $(WEB_BUILD) -j $(JOBS) --target marey_web_bench
	cmake --build $(BUILD) -j $(JOBS) --target marey-bench
	node bench/web/bench.mjs --web $(WEB_BUILD) --native $(BUILD)/marey-bench

install: build
	cmake --install $(BUILD)

clean:
	rm -rf $(BUILD) build-asan $(WEB_BUILD) out
