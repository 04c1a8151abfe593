#!/usr/bin/env bash
# Builds ThreadSanitizer-instrumented drop-ins for Debian's abseil and gRPC libraries, so that
# `make test-tsan-grpc` can run the gRPC-based tests under TSan (docs/reliability.md,
# "Sanitizers").
#
# Why: Debian's libgrpc and libabsl are not built with -fsanitize=thread. Their mutexes and
# condition variables are invisible to TSan, so every hand-off between gRPC's threads and ours
# (a request parsed on one thread and answered on another) is reported as a race.
#
# What: the Debian source packages of exactly the installed versions (so the ABI and sonames
# match: libabsl_*.so.20220623, libgpr/libgrpc.so.29, libgrpc++.so.1.51), compiled with GCC and
# -fsanitize=thread, installed as shared libraries under PREFIX/lib. Nothing is relinked: the
# tsan build's test binaries load these in place of the system ones through LD_LIBRARY_PATH.
# Protobuf, OpenSSL, c-ares and re2 stay uninstrumented: they hold no synchronisation that
# orders our threads (uninstrumented code is never reported, only not checked).
#
# Usage: scripts/build-tsan-grpc.sh [PREFIX]      (default build/tsan-deps; about 25 min on
# 2 cores). Needs deb-src entries for apt (`apt-get source`); installs libprotoc-dev when it is
# missing; re-running skips finished steps.
set -euo pipefail

prefix=$(realpath -m "${1:-build/tsan-deps}")
work="$prefix/src"
jobs=${JOBS:-$(nproc)}
mkdir -p "$work" "$prefix/lib"

# gRPC generates its reflection service's code with its own plugin, which links libprotoc.
if ! dpkg-query -W -f='${Status}' libprotoc-dev 2>/dev/null | grep -q 'install ok installed'; then
  sudo_cmd=()
  [[ $(id -u) -ne 0 ]] && sudo_cmd=(sudo)
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends \
    libprotoc-dev
fi

source_version() { dpkg-query -W -f '${source:Version}' "$1"; }
absl_version=$(source_version libabsl-dev)
grpc_version=$(source_version libgrpc++-dev)
echo "build-tsan-grpc: abseil $absl_version, grpc $grpc_version -> $prefix"

flags="-fsanitize=thread -O1 -g1 -fno-omit-frame-pointer"

fetch() {  # fetch PACKAGE VERSION: unpacks the Debian source (patches applied) under $work
  local dir
  dir=$(find "$work" -maxdepth 1 -type d -name "$1-*" | head -n 1)
  if [[ -z "$dir" ]]; then
    if ! (cd "$work" && apt-get source --download-only "$1=$2" >/dev/null); then
      echo "build-tsan-grpc: 'apt-get source $1=$2' failed; add a deb-src line for" \
        "bookworm (and bookworm-security) to /etc/apt/sources.list.d and run apt-get update" >&2
      exit 1
    fi
    (cd "$work" && dpkg-source -x --no-check "$1_$2.dsc" >/dev/null)
    dir=$(find "$work" -maxdepth 1 -type d -name "$1-*" | head -n 1)
  fi
  echo "$dir"
}

# Both builds: instrumented, C++17 and shared, as Debian's packages are.
configure=(-G Ninja -DCMAKE_BUILD_TYPE=None -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags"
  -DCMAKE_CXX_STANDARD=17 -DBUILD_SHARED_LIBS=ON)

if [[ ! -f "$prefix/.absl-done" ]]; then
  src=$(fetch abseil "$absl_version")
  # The options of Debian's debian/rules: C++17, shared (sonames carry the LTS date).
  cmake -S "$src" -B "$work/absl-build" "${configure[@]}" -DBUILD_TESTING=OFF \
    -DCMAKE_INSTALL_PREFIX="$prefix" -DCMAKE_INSTALL_LIBDIR=lib >/dev/null
  cmake --build "$work/absl-build" -j "$jobs"
  cmake --install "$work/absl-build" >/dev/null
  touch "$prefix/.absl-done"
fi

if [[ ! -f "$prefix/.grpc-done" ]]; then
  src=$(fetch grpc "$grpc_version")
  # Debian's providers (system protobuf, c-ares, re2, OpenSSL, zlib), abseil from $prefix.
  cmake -S "$src" -B "$work/grpc-build" "${configure[@]}" -DgRPC_BUILD_TESTS=OFF \
    -DCMAKE_PREFIX_PATH="$prefix" \
    -DgRPC_ABSL_PROVIDER=package -DgRPC_CARES_PROVIDER=package \
    -DgRPC_PROTOBUF_PROVIDER=package -DgRPC_RE2_PROVIDER=package \
    -DgRPC_SSL_PROVIDER=package -DgRPC_ZLIB_PROVIDER=package \
    -DgRPC_BACKWARDS_COMPATIBILITY_MODE=OFF -DgRPC_BUILD_CSHARP_EXT=OFF \
    -DgRPC_BUILD_GRPC_CSHARP_PLUGIN=OFF \
    -DgRPC_BUILD_GRPC_NODE_PLUGIN=OFF -DgRPC_BUILD_GRPC_OBJECTIVE_C_PLUGIN=OFF \
    -DgRPC_BUILD_GRPC_PHP_PLUGIN=OFF -DgRPC_BUILD_GRPC_PYTHON_PLUGIN=OFF \
    -DgRPC_BUILD_GRPC_RUBY_PLUGIN=OFF >/dev/null
  # Only the libraries dogserve, dogctl and the tests load (ldd of dogserve).
  cmake --build "$work/grpc-build" -j "$jobs" --target gpr grpc grpc++ grpc++_reflection \
    address_sorting upb
  find "$work/grpc-build" -maxdepth 1 -name 'lib*.so*' -exec cp -a {} "$prefix/lib/" \;
  touch "$prefix/.grpc-done"
fi

# The drop-ins must carry the system libraries' sonames, or the loader would take the system
# ones and TSan would see nothing.
for lib in libgrpc.so.29 libgpr.so.29 libgrpc++.so.1.51 libgrpc++_reflection.so.1.51 \
  libupb.so.29 libaddress_sorting.so.29 libabsl_synchronization.so.20220623 \
  libabsl_base.so.20220623; do
  if [[ ! -e "$prefix/lib/$lib" ]]; then
    echo "build-tsan-grpc: $prefix/lib/$lib is missing (a soname differs from Debian's)" >&2
    exit 1
  fi
done
echo "build-tsan-grpc: done; run 'make test-tsan-grpc'"
