#!/usr/bin/env bash
# Every GPU figure of docs/performance.md and the gpu-labelled tests in one run on a GPU machine:
# the CUDA tests, engine_bench (cuda backend, batch 1 and 16) with PyTorch on the same card, and
# dogctl bench against dogserve serving the shipped models (the default vgg_fcn8s, vgg_fcn32s and
# alex_fcn32s). Writes logs and JSON to OUT and prints a short summary; each part has a time limit
# so that the whole run stays bounded.
set -uo pipefail

usage() {
  cat <<'EOF'
Usage: scripts/gpu_report.sh [--bin DIR] [--tests DIR] [--bench DIR] [--out DIR] [--parts LIST]

  --bin DIR     dogserve and dogctl (default build/cuda-release/bin)
  --tests DIR   the gpu test binaries (default build/cuda-release/tests)
  --bench DIR   engine_bench (default build/cuda-release/bench)
  --out DIR     logs and JSON (default out/gpu-report)
  --parts LIST  comma-separated subset of tests,engine,serve (default all three)

Build first with `cmake --preset cuda-release && cmake --build build/cuda-release`. The engine
part needs Python with PyTorch (CUDA) and onnx for the bench models and the PyTorch peer.
Serving settings: SERVE_ARGS (default: 12 workers, 2 sessions and max-batch 16 per model);
GRPC_PORT and METRICS_PORT (default 50071 and 9471).
EOF
}

bin=build/cuda-release/bin tests=build/cuda-release/tests bench=build/cuda-release/bench
out=out/gpu-report parts=tests,engine,serve
while [[ $# -gt 0 ]]; do
  case $1 in
    --bin) bin=$2; shift 2 ;;
    --tests) tests=$2; shift 2 ;;
    --bench) bench=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --parts) parts=$2; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "gpu_report.sh: unknown argument '$1'" >&2; usage >&2; exit 2 ;;
  esac
done
mkdir -p "$out"
start=$(date +%s)
step() { echo "== $1 (+$(( $(date +%s) - start )) s)"; }
python=${PYTHON:-python3}
failed=0

if command -v nvidia-smi >/dev/null; then
  nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader | tee "$out/gpu.txt"
else
  echo "nvidia-smi not found: no NVIDIA driver here" | tee "$out/gpu.txt"
fi

if [[ ,$parts, == *,tests,* ]]; then
  step "gpu tests"
  for t in engine_cuda_kernels_test engine_conformance_gpu_test server_gpu_test server_device_test; do
    timeout 150 "$tests/$t" --gtest_brief=1 >"$out/$t.txt" 2>&1
    rc=$?
    echo "$t: exit $rc;" $(grep -E '^\[  (PASSED|SKIPPED|FAILED)  \] [0-9]+ test' "$out/$t.txt")
    [[ $rc == 0 ]] || failed=1
  done
fi

if [[ ,$parts, == *,engine,* ]]; then
  step "bench models"
  models=$out/bench-models
  "$python" training/fixtures/make_fixtures.py --bench --out "$models" >"$out/fixtures.txt" 2>&1 ||
    { echo "make_fixtures failed: $out/fixtures.txt"; failed=1; }
  step "engine_bench (cuda)"
  DOG_BENCH_MODELS=$models DOG_BENCH_BACKENDS=cuda DOG_BENCH_BATCHES=1,16 \
    DOG_BENCH_ITERATIONS=${ITERATIONS:-20} DOG_BENCH_PEERS=0 DOG_BENCH_DEVICE_REPEATS=20 \
    timeout 300 "$bench/engine_bench" --benchmark_out="$out/engine_bench.json" \
    --benchmark_out_format=json >"$out/engine_bench.txt" 2>&1 || failed=1
  grep -E '^device/' "$out/engine_bench.txt" | head -24
  step "PyTorch peer"
  timeout 240 "$python" bench/engine/torch_peer.py --models "$models" --batches 1,16 \
    --iterations 100 --ours "$out/engine_bench.json" --profile 14 >"$out/torch_peer.txt" 2>&1 ||
    failed=1
  sed -n '/^Ratios/,$p' "$out/torch_peer.txt"
fi

if [[ ,$parts, == *,serve,* ]]; then
  step "dogserve (shipped models)"
  gpu_memory() {
    command -v nvidia-smi >/dev/null &&
      echo "$1: $(nvidia-smi --query-gpu=memory.used,memory.total --format=csv,noheader)" >>"$out/gpu_memory.txt"
  }
  gpu_memory "before dogserve"
  serve_args=${SERVE_ARGS:---workers 12 --model-defaults.sessions 2 --model-defaults.max-batch 16 --model-defaults.max-queue-delay-us 500}
  # shellcheck disable=SC2086  # SERVE_ARGS is a list of flags
  "$bin/dogserve" --config configs/dogserve.yaml --listen 127.0.0.1:${GRPC_PORT:-50071} \
    --metrics-listen 127.0.0.1:${METRICS_PORT:-9471} $serve_args >"$out/dogserve.log" 2>&1 &
  server=$!
  for _ in $(seq 300); do
    grep -q "dogserve: serving gRPC on" "$out/dogserve.log" && break
    kill -0 $server 2>/dev/null || break
    sleep 1
  done
  if ! grep -q "dogserve: serving gRPC on" "$out/dogserve.log"; then
    echo "dogserve did not come up: $out/dogserve.log"; tail -5 "$out/dogserve.log"; failed=1
  else
    gpu_memory "dogserve serving, idle"
    load() {
      local tag=$1; shift
      timeout 90 "$bin/dogctl" bench --server 127.0.0.1:${GRPC_PORT:-50071} --warmup-s 1 --window-ms 2000 \
        --stability-windows 2 --max-windows 3 --json "$out/serve_$tag.json" "$@" \
        >"$out/serve_$tag.txt" 2>&1 || failed=1
      echo "$tag: $(grep -E '^conc' "$out/serve_$tag.txt" | head -1)"
    }
    # The default model (the first CNN of configs/dogserve.yaml), then vgg_fcn32s as the earlier
    # tables of docs/performance.md measured it.
    load vgg8s_uint8_c1 --task segment --model vgg_fcn8s --plane-dtype uint8 --concurrency 1
    load vgg8s_uint8_c16 --task segment --model vgg_fcn8s --plane-dtype uint8 --concurrency 16 \
      --connections 4
    load vgg8s_orient_c1 --task orient --model vgg_fcn8s --plane-dtype uint8 --concurrency 1
    load vgg_uint8_c1 --task segment --model vgg_fcn32s --plane-dtype uint8 --concurrency 1
    load vgg_uint8_c16 --task segment --model vgg_fcn32s --plane-dtype uint8 --concurrency 16 \
      --connections 4
    load vgg_float16_c1 --task segment --model vgg_fcn32s --plane-dtype float16 --concurrency 1
    load vgg_float32_c1 --task segment --model vgg_fcn32s --plane-dtype float32 --concurrency 1
    load vgg_orient_c1 --task orient --model vgg_fcn32s --plane-dtype uint8 --concurrency 1
    load alex_uint8_c1 --task segment --model alex_fcn32s --plane-dtype uint8 --concurrency 1
    load alex_uint8_c16 --task segment --model alex_fcn32s --plane-dtype uint8 --concurrency 16 \
      --connections 4
    gpu_memory "dogserve after the loads"
    curl -s 127.0.0.1:${METRICS_PORT:-9471}/metrics >"$out/metrics.txt" || true
  fi
  kill -TERM $server 2>/dev/null
  wait $server 2>/dev/null
fi
step "done: $out"
exit $failed
