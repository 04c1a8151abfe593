# The whole set-up on a fresh Debian 12 machine: `make run` or `make test`.
# Each installs missing apt dependencies, configures (CMake preset "default": Release,
# CUDA and oneDNN auto-detected) and builds into build/ (binaries in build/bin/).
JOBS ?= $(shell nproc)
PRESET ?= default
ARGS ?=

.PHONY: all deps configure build run test clean format

all: build

deps:
	@bash scripts/install-deps.sh

configure: deps
	cmake --preset $(PRESET)

build: deps
	@test -f build/build.ninja || cmake --preset $(PRESET)
	cmake --build build -j $(JOBS)

# Serves the shipped default configuration: gRPC on 0.0.0.0:50051, metrics on :9464.
run: build
	./build/bin/dogserve --config configs/dogserve.yaml $(ARGS)

# Unit, integration, end-to-end and Python tests (GPU tests skip without a device).
test: build
	ctest --test-dir build --output-on-failure -j $(JOBS) $(ARGS)

clean:
	rm -rf build

format:
	git ls-files '*.cc' '*.h' '*.cu' | xargs clang-format -i
