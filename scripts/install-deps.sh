#!/usr/bin/env bash
# Installs every build and test dependency of dogserve from Debian's apt, and nothing else.
# Idempotent: packages already present are not touched, and apt is not called when none is missing.
# Usage: scripts/install-deps.sh [--print]   (--print lists the packages and exits)
set -euo pipefail

packages=(
  # toolchain and build
  build-essential cmake ninja-build pkg-config git
  # wire, domain and engine libraries
  libgrpc++-dev libgrpc-dev protobuf-compiler protobuf-compiler-grpc libprotobuf-dev
  libeigen3-dev libopencv-dev prometheus-cpp-dev libyaml-cpp-dev zlib1g-dev
  libdnnl-dev ocl-icd-opencl-dev libonnx-dev
  # annotation formats of dogctl label: JSON (COCO, Label Studio) and XML (CVAT)
  nlohmann-json3-dev libtinyxml2-dev
  # tests, benchmarks, fuzzing
  libgtest-dev libgmock-dev libbenchmark-dev clang-14 libfuzzer-14-dev libclang-rt-14-dev
  # end-to-end tests: a real Prometheus and promtool, Python clients generated from proto/
  prometheus python3 python3-grpcio python3-grpc-tools python3-protobuf python3-numpy
  python3-jsonschema python3-yaml python3-matplotlib python3-scipy
  # training pipeline, engine fixtures and the LibTorch benchmark peer (CPU builds)
  python3-torch python3-onnx libtorch-dev
)

if [[ ${1:-} == --print ]]; then
  printf '%s\n' "${packages[@]}"
  exit 0
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done

if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

sudo_cmd=()
if [[ $(id -u) -ne 0 ]]; then
  sudo_cmd=(sudo)
fi
echo "install-deps: installing ${#missing[@]} missing packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -q
"${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
