#!/usr/bin/env bash
# The whole training pipeline: simulate a dataset, shard it, train, evaluate, export and write
# the model cards. Runs on a GPU machine (CUDA PyTorch) or on a CPU (set DEVICE=cpu and smaller
# sizes). Every step prints progress; every artefact lands under $WORK and, for the shipped
# models, under $MODELS/<name>/<version>/.
#
#   BIN=build/bin WORK=/tmp/dogtrain MODELS=models training/pipeline.sh
#
# Knobs (environment): FRAMES, TRAIN_SEEDS, VAL_SEEDS, TEST_SEEDS, BASE_SEED (first seed of each
# split and family, dogsim dataset --base-seed; default 1), SIM_THREADS, PARTICLES,
# NEWBORN, ROWS, COLS, ITERS, BATCH, CROP, ARCHS ("vgg_fcn32s alex_fcn32s"), VGG_WIDTH,
# ALEX_WIDTH, ALEX_CONV1_STRIDE (4, or 2: dogtrain.train --alex-conv1-stride), FC_SIZE,
# ENCODING, RANGE, WEIGHT, LR, DEVICE, WORKERS, VERSION, PYTHON, AMP (set: bf16 autocast on
# CUDA), TIME_BUDGET (seconds of training per model, 0: ITERS only), PARALLEL (set: train,
# evaluate and export the ARCHS concurrently, one log per arch under $WORK/runs),
# ROTATION_STEP (rotation invariance on every n-th test frame; 0: skip), ERROR_FRAME_STEP (where
# the false positives are, dogtrain.error_analysis on every n-th test frame; 0: skip), RESIDENT
# (set: training frames held in device memory, batches assembled there), STOP_AFTER (seconds of
# training in this invocation; the run stops with a resumable checkpoint and running the
# pipeline again with the same WORK continues it, then evaluates and exports once training is
# finished), WARM_START (a models root: each arch continues from the weights of its highest
# version there, dogtrain.warm_start; same width, fc, heads and encoding; an arch with no version
# there, e.g. alex_fcn4s, starts incrementally from its family's fcn32s export), TEACHER (an
# exported model.onnx every arch distils from, dogtrain.distill; same input encoding and range),
# DISTILL_WEIGHT (share of the distillation loss, default 0.5), DISTILL_TEMPERATURE (default 2).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
BIN=${BIN:-$here/../build/bin}
WORK=${WORK:-/tmp/dogtrain}
MODELS=${MODELS:-$here/../models}
PYTHON=${PYTHON:-python3}
FRAMES=${FRAMES:-80}
TRAIN_SEEDS=${TRAIN_SEEDS:-4}
VAL_SEEDS=${VAL_SEEDS:-4}
TEST_SEEDS=${TEST_SEEDS:-4}
BASE_SEED=${BASE_SEED:-1}
SIM_THREADS=${SIM_THREADS:-$(nproc)}
ROWS=${ROWS:-600}
COLS=${COLS:-600}
PARTICLES=${PARTICLES:-2000000}
NEWBORN=${NEWBORN:-200000}
ITERS=${ITERS:-3000}
BATCH=${BATCH:-8}
CROP=${CROP:-320}
ARCHS=${ARCHS-"vgg_fcn32s alex_fcn32s"}  # set but empty: data only (simulate + shard)
VGG_WIDTH=${VGG_WIDTH:-16}
ALEX_WIDTH=${ALEX_WIDTH:-32}
ALEX_CONV1_STRIDE=${ALEX_CONV1_STRIDE:-4}
FC_SIZE=${FC_SIZE:-256}
ENCODING=${ENCODING:-2}
RANGE=${RANGE:-20}
WEIGHT=${WEIGHT:-40}
LR=${LR:-3.6e-4}
DEVICE=${DEVICE:-cuda}
WORKERS=${WORKERS:-8}
VERSION=${VERSION:-1}
TIME_BUDGET=${TIME_BUDGET:-0}
ROTATION_STEP=${ROTATION_STEP:-5}
ERROR_FRAME_STEP=${ERROR_FRAME_STEP:-8}
export PYTHONPATH="$here${PYTHONPATH:+:$PYTHONPATH}" PYTHONUNBUFFERED=1

step() { printf '\n== %s (%s)\n' "$1" "$(date +%T)"; }
# Whether the run folder $1 holds a finished training (history.json written by dogtrain.train).
finished() {
  [[ -f $1/history.json ]] && "$PYTHON" -c 'import json, sys
sys.exit(0 if json.load(open(sys.argv[1])).get("finished") else 1)' "$1/history.json"
}

# The model.onnx of the highest version under the model folder $1; empty when it has none (or
# does not exist: find's failure must not end the pipeline under set -e).
newest_export() {
  find "$1" -mindepth 2 -maxdepth 2 -name model.onnx 2>/dev/null | sort -V | tail -n 1 || true
}

mkdir -p "$WORK"
if [[ ! -f $WORK/recordings/manifest.json ]]; then
  step "simulate: ${FRAMES} frames x (${TRAIN_SEEDS}+${VAL_SEEDS}+${TEST_SEEDS}) seeds x 5 families"
  "$BIN/dogsim" dataset --out "$WORK/recordings" --frames "$FRAMES" --train-seeds "$TRAIN_SEEDS" \
    --val-seeds "$VAL_SEEDS" --test-seeds "$TEST_SEEDS" --base-seed "$BASE_SEED" \
    --threads "$SIM_THREADS" --rows "$ROWS" --cols "$COLS" --particles "$PARTICLES" \
    --newborn "$NEWBORN"
fi
if [[ ! -f $WORK/shards/manifest.json ]]; then
  step "shard recordings into NPY"
  "$BIN/dogctl" dataset --manifest "$WORK/recordings/manifest.json" --out "$WORK/shards" \
    --threads "$SIM_THREADS"
fi

model_pipeline() {
  local arch=$1 width=$VGG_WIDTH run=$WORK/runs/$1 out=$MODELS/$1/$VERSION
  local conv1=()
  [[ $arch == alex_* ]] && width=$ALEX_WIDTH && conv1=(--alex-conv1-stride "$ALEX_CONV1_STRIDE")
  local rotations=()
  [[ $ROTATION_STEP != 0 ]] && rotations=(--rotations --rotation-frame-step "$ROTATION_STEP")
  if ! finished "$run"; then
    local resume=()
    [[ -f $run/checkpoint.pt ]] && resume=(--resume "$run/checkpoint.pt")
    local init=()
    if [[ -n ${WARM_START:-} ]]; then
      local from
      local from_arch=$arch
      from=$(newest_export "$WARM_START/$arch")
      if [[ -z $from ]]; then  # incremental (thesis §5.1.4): from the family's 32s export
        from_arch=${arch%%fcn*}fcn32s
        from=$(newest_export "$WARM_START/$from_arch")
      fi
      if [[ -z $from ]]; then
        echo "WARM_START=$WARM_START: no $arch/<version>/model.onnx (nor $from_arch/...)" >&2
        return 1
      fi
      [[ $from_arch == "$arch" ]] ||
        echo "$arch: no export of its own in $WARM_START; starting incrementally from $from"
      init=(--init-onnx "$from")
    fi
    local teacher=()
    [[ -n ${TEACHER:-} ]] && teacher=(--teacher "$TEACHER" --distill-weight
      "${DISTILL_WEIGHT:-0.5}" --distill-temperature "${DISTILL_TEMPERATURE:-2}")
    step "train $arch (width $width, fc $FC_SIZE, encoding $ENCODING, t=$RANGE, weight $WEIGHT)"
    "$PYTHON" -m dogtrain.train --data "$WORK/shards" --out "$run" --arch "$arch" --heads \
      --width "$width" --fc-size "$FC_SIZE" --encoding "$ENCODING" --range "$RANGE" \
      --weight "$WEIGHT" --lr "$LR" --iters "$ITERS" --batch "$BATCH" --crop "$CROP" --rotate \
      --time-budget-s "$TIME_BUDGET" --device "$DEVICE" --workers "$WORKERS" ${AMP:+--amp} \
      "${conv1[@]}" "${teacher[@]}" \
      ${RESIDENT:+--resident} --stop-after-s "${STOP_AFTER:-0}" "${init[@]}" "${resume[@]}"
    if ! finished "$run"; then
      echo "$arch: training not finished yet; run the pipeline again with WORK=$WORK to go on"
      return 0
    fi
  fi
  step "evaluate $arch on the test split"
  "$PYTHON" -m dogtrain.evaluate --data "$WORK/shards" --checkpoint "$run/checkpoint.pt" \
    --out "$run/eval" --device "$DEVICE" "${rotations[@]}"
  if [[ $ERROR_FRAME_STEP != 0 ]]; then
    step "where the false positives of $arch are (every ${ERROR_FRAME_STEP}th test frame)"
    "$PYTHON" -m dogtrain.error_analysis --data "$WORK/shards" --checkpoint "$run/checkpoint.pt" \
      --report "$run/eval/report.json" --frame-step "$ERROR_FRAME_STEP" --out "$run/errors" \
      --device "$DEVICE"
  fi
  step "export $arch"
  "$PYTHON" -m dogtrain.export --checkpoint "$run/checkpoint.pt" --out "$out" --rows "$ROWS" \
    --cols "$COLS" --metrics "$run/eval/report.json" \
    --training-data "dogsim dataset: 5 families, ${TRAIN_SEEDS}/${VAL_SEEDS}/${TEST_SEEDS} seeds per family (train/val/test) from base seed ${BASE_SEED}, ${FRAMES} frames each, ${ROWS}x${COLS}"
  "$PYTHON" -m dogtrain.card --run "$run" --model "$out"
}

pids=()
for arch in $ARCHS; do
  if [[ -n ${PARALLEL:-} ]]; then
    mkdir -p "$WORK/runs"
    model_pipeline "$arch" >"$WORK/runs/$arch.log" 2>&1 &
    pids+=($!)
    echo "started $arch (log: $WORK/runs/$arch.log)"
  else
    model_pipeline "$arch"
  fi
done
status=0
for pid in "${pids[@]}"; do wait "$pid" || status=1; done
[[ $status == 0 ]] || { echo "a model pipeline failed: see $WORK/runs/*.log" >&2; exit 1; }
step "done"
