# The whole set-up on a fresh Debian 12 machine: `make run` or `make test`.
# Each installs missing apt dependencies, configures (CMake preset "default": Release,
# CUDA and oneDNN auto-detected) and builds into build/ (binaries in build/bin/).
JOBS ?= $(shell nproc)
PRESET ?= default
ARGS ?=

.PHONY: all deps configure build run test test-asan test-asan-all test-tsan test-tsan-grpc fuzz clean \
	format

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

# Sanitizer builds (docs/reliability.md, "Sanitizers"), each in its own build/<preset> folder.
# test-asan: the core, wire and server tests and the fuzz corpus replays under AddressSanitizer +
# UndefinedBehaviorSanitizer, building only what they need (CI runs it after `make test`).
# test-asan-all: the whole suite under ASan + UBSan. test-tsan: under ThreadSanitizer, every test
# that runs no gRPC (labels grpc, e2e, python, deploy left out: Debian's gRPC is not built with
# TSan, so its synchronisation is invisible and every call reports races in gRPC's hand-offs).
SANITIZER_AREAS ?= core wire server fuzz
empty :=
space := $(empty) $(empty)

test-asan: deps
	@test -f build/asan/build.ninja || cmake --preset asan
	cmake --build build/asan -j $(JOBS) --target $(addprefix tests_,$(SANITIZER_AREAS))
	ctest --preset asan -j $(JOBS) -L '^($(subst $(space),|,$(strip $(SANITIZER_AREAS))))$$' $(ARGS)

test-asan-all: deps
	@test -f build/asan/build.ninja || cmake --preset asan
	cmake --build build/asan -j $(JOBS)
	ctest --preset asan -j $(JOBS) $(ARGS)

test-tsan: deps
	@test -f build/tsan/build.ninja || cmake --preset tsan
	cmake --build build/tsan -j $(JOBS)
	ctest --preset tsan -j $(JOBS) -LE '^(grpc|e2e|python|deploy)$$' $(ARGS)

# test-tsan-grpc: the tests that run gRPC (labels grpc, e2e, python, deploy) under ThreadSanitizer,
# with abseil and gRPC rebuilt with -fsanitize=thread from Debian's sources
# (scripts/build-tsan-grpc.sh: about 25 min once, into TSAN_DEPS) and linked into the tsan build
# in place of Debian's, so gRPC's synchronisation is visible. deploy.docker is left out: it checks
# the release image's package list against the libraries the build's binaries load.
TSAN_DEPS ?= build/tsan-deps
test-tsan-grpc: deps
	@test -f $(TSAN_DEPS)/.grpc-done || bash scripts/build-tsan-grpc.sh $(TSAN_DEPS)
	cmake --preset tsan -DDOG_TSAN_LIBRARY_DIR=$(abspath $(TSAN_DEPS))/lib
	cmake --build build/tsan -j $(JOBS)
	ctest --preset tsan -j $(JOBS) -L '^(grpc|e2e|python|deploy)$$' -E '^deploy\.docker$$' $(ARGS)

# libFuzzer campaigns: every target for FUZZ_TIME seconds (scripts/fuzz.sh --help).
FUZZ_TIME ?= 300
fuzz: deps
	scripts/fuzz.sh --time $(FUZZ_TIME) --parallel $(JOBS) $(ARGS)

clean:
	rm -rf build

format:
	git ls-files '*.cc' '*.h' '*.cu' | xargs clang-format -i
