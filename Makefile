# Quick start: `make run` builds the default world into out/, `make test` runs every test.
BUILD   ?= build
JOBS    ?= 2
OUT     ?= out
LAUNCHER := $(shell command -v ccache >/dev/null 2>&1 && echo -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)

.PHONY: all deps configure build tools run test bench spec-docs format format-check clean

all: build

deps:
	@bash deps/install.sh

$(BUILD)/build.ninja: | deps tools
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release $(LAUNCHER)

configure: deps $(BUILD)/build.ninja

build: configure
	cmake --build $(BUILD) -j $(JOBS)

run: build
	./$(BUILD)/worldsmith build -o $(OUT)

# The Khronos glTF-Validator and glTF-Transform (with Google's Draco decoder), pinned by tools/package-lock.json.
tools/node_modules/.package-lock.json: tools/package.json tools/package-lock.json | deps
	cd tools && npm ci --no-audit --no-fund

tools: tools/node_modules/.package-lock.json

test: build tools
	ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS)

# The generated tables of the world schema and spec reference (from the parser's section tables) and of the QA rules schema and docs (from the rules tables).
spec-docs: build
	./$(BUILD)/pipeline/worldsmith_spec_docs .

# The C++ sources as .clang-format lays them out (raw JSON strings in the tests stay as written).
FORMAT_FILES = $(shell git ls-files '*.cpp' '*.h' | grep -v '^tests/data/')
format: | deps
	@clang-format -i $(FORMAT_FILES)

format-check: | deps
	@clang-format --dry-run --Werror $(FORMAT_FILES) && echo "format: $(words $(FORMAT_FILES)) files as .clang-format lays them out"

bench: build
	bash bench/run.sh $(BUILD)

clean:
	rm -rf $(BUILD) $(OUT)
