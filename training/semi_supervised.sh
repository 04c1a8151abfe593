#!/usr/bin/env bash
# Semi-supervised comparison (thesis §3.3 and §5.3, issue 7): does adding CNN-labelled data help?
#
#   BIN=build/bin DATA=SHARDS CHECKPOINT=runs/alex/checkpoint.pt MODEL=models/alex_fcn32s/4 \
#     WORK=/tmp/semi training/semi_supervised.sh
#
# 1. Simulates recordings that no split of DATA contains (seeds from BASE_SEED; their ground truth
#    is ignored: they stand for unlabelled drives), unless $WORK/unlabelled exists.
# 2. Serves MODEL (the export of CHECKPOINT) with dogserve on the cpu backend and labels every
#    frame with `dogctl label --auto` (Orient, DBSCAN clusters, false-positive suppression:
#    MIN_P, MIN_CELLS, MIN_NV), then shards the automatic labels with `dogctl dataset`.
# 3. Continues training CHECKPOINT twice for the same ITERS from the same seed: on DATA's train
#    split alone ("without") and on DATA's train split plus the automatic labels ("with").
# 4. Evaluates the start point and both runs on DATA's test split and writes
#    $WORK/semi_supervised.md and .json (AUC, F1, accuracy, headings), with the automatic
#    labels scored against the simulator's truth of the same drives (which training never sees).
#
# Knobs (environment): FRAMES, SEEDS, BASE_SEED, ROWS, COLS, SIM_THREADS, ITERS, LR, BATCH,
# CROP, SEED (of both trainings), DEVICE, WORKERS, PYTHON, PORT, MIN_P, MIN_CELLS, MIN_NV,
# PARALLEL (set: both trainings at once).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
BIN=${BIN:-$here/../build/bin}
: "${DATA:?DATA: the labelled dataset directory (dogctl dataset) is required}"
: "${CHECKPOINT:?CHECKPOINT: the checkpoint.pt that labels and is fine-tuned is required}"
: "${MODEL:?MODEL: the exported model directory of CHECKPOINT (with model.onnx) is required}"
WORK=${WORK:-/tmp/dogtrain-semi}
PYTHON=${PYTHON:-python3}
FRAMES=${FRAMES:-30}
SEEDS=${SEEDS:-2}
BASE_SEED=${BASE_SEED:-500}
ROWS=${ROWS:-600}
COLS=${COLS:-600}
SIM_THREADS=${SIM_THREADS:-$(nproc)}
ITERS=${ITERS:-600}
LR=${LR:-1e-4}
BATCH=${BATCH:-4}
CROP=${CROP:-256}
SEED=${SEED:-1}
DEVICE=${DEVICE:-cpu}
WORKERS=${WORKERS:-1}
PORT=${PORT:-50091}
MIN_P=${MIN_P:-0.5}
MIN_CELLS=${MIN_CELLS:-5}
MIN_NV=${MIN_NV:-0}
export PYTHONPATH="$here${PYTHONPATH:+:$PYTHONPATH}" PYTHONUNBUFFERED=1

step() { printf '\n== %s (%s)\n' "$1" "$(date +%T)"; }
[[ -f $MODEL/model.onnx ]] || { echo "MODEL: $MODEL/model.onnx does not exist" >&2; exit 2; }
[[ -f $CHECKPOINT ]] || { echo "CHECKPOINT: $CHECKPOINT does not exist" >&2; exit 2; }
[[ -f $DATA/manifest.json ]] || { echo "DATA: $DATA/manifest.json does not exist" >&2; exit 2; }
mkdir -p "$WORK"

if [[ ! -f $WORK/unlabelled/manifest.json ]]; then
  step "simulate unlabelled drives: $SEEDS seeds x 5 families x $FRAMES frames (seeds from $BASE_SEED)"
  "$BIN/dogsim" dataset --out "$WORK/unlabelled" --frames "$FRAMES" --train-seeds "$SEEDS" \
    --val-seeds 0 --test-seeds 0 --base-seed "$BASE_SEED" --threads "$SIM_THREADS" \
    --rows "$ROWS" --cols "$COLS"
fi

if [[ ! -f $WORK/auto_shards/manifest.json ]]; then
  step "serve $MODEL and label every frame automatically"
  name=$(basename "$(dirname "$MODEL")")
  rm -rf "$WORK/repo" && mkdir -p "$WORK/repo/$name/1"
  cp "$MODEL/model.onnx" "$WORK/repo/$name/1/"
  "$BIN/dogserve" --models-dir "$WORK/repo" --model-scan true --backend cpu \
    --listen "127.0.0.1:$PORT" --metrics-listen "" >"$WORK/dogserve.log" 2>&1 &
  server=$!
  trap 'kill $server 2>/dev/null || true' EXIT
  for _ in $(seq 100); do
    (exec 3<>"/dev/tcp/127.0.0.1/$PORT") 2>/dev/null && break
    kill -0 $server 2>/dev/null || { cat "$WORK/dogserve.log" >&2; exit 1; }
    sleep 0.2
  done
  mapfile -t recordings < <("$PYTHON" -c "import json,sys; m=json.load(open(sys.argv[1]))
for r in m['recordings']: print(r['file'])" "$WORK/unlabelled/manifest.json")
  mkdir -p "$WORK/auto"
  for rec in "${recordings[@]}"; do
    base=$(basename "$rec" .dogrec)
    "$BIN/dogctl" label "$WORK/unlabelled/$rec" --out "$WORK/auto/$base" --server "127.0.0.1:$PORT" \
      --model "$name" --task orient --formats coco --auto --auto-out "$WORK/auto/$base.dogrec" \
      --min-p "$MIN_P" --min-cluster-cells "$MIN_CELLS" --min-normalized-velocity "$MIN_NV"
  done
  kill $server && wait $server 2>/dev/null || true
  trap - EXIT
  step "shard the automatic labels"
  "$BIN/dogctl" dataset "$WORK"/auto/*.dogrec --split train --out "$WORK/auto_shards"
fi
if [[ ! -f $WORK/unlabelled_truth/manifest.json ]]; then
  step "shard the simulator's truth of the same drives (only to score the automatic labels)"
  "$BIN/dogctl" dataset --manifest "$WORK/unlabelled/manifest.json" --out "$WORK/unlabelled_truth"
fi

config() {  # the architecture of CHECKPOINT as dogtrain.train flags
  "$PYTHON" - "$CHECKPOINT" <<'EOF'
import sys, torch
c = torch.load(sys.argv[1], map_location="cpu")["config"]
flags = ["--arch", c["arch"], "--width", str(c["width"]), "--fc-size", str(c["fc_size"]),
         "--fc6-kernel", str(c["fc6_kernel"]), "--encoding", str(c["encoding"]),
         "--range", str(c["range_t"]), "--weight", str(c["weight"])]
if c["heads"]: flags.append("--heads")
if not c["batch_norm"]: flags.append("--no-batch-norm")
if c["no_discretize"]: flags.append("--no-discretize")
print(" ".join(flags))
EOF
}
read -r -a arch_flags <<<"$(config)"

run() {  # run NAME DATA_DIRS
  local out=$WORK/runs/$1
  step "train '$1' from the checkpoint: $ITERS iterations on $2"
  "$PYTHON" -m dogtrain.train --data "$2" --out "$out" "${arch_flags[@]}" --init "$CHECKPOINT" \
    --lr "$LR" --lr-policy fixed --iters "$ITERS" --batch "$BATCH" --crop "$CROP" --rotate \
    --seed "$SEED" --device "$DEVICE" --workers "$WORKERS"
  step "evaluate '$1' on the test split"
  "$PYTHON" -m dogtrain.evaluate --data "$DATA" --checkpoint "$out/checkpoint.pt" \
    --out "$out/eval" --device "$DEVICE"
}
mkdir -p "$WORK/runs"
if [[ ! -f $WORK/runs/start/report.json ]]; then
  step "evaluate the start point on the test split"
  "$PYTHON" -m dogtrain.evaluate --data "$DATA" --checkpoint "$CHECKPOINT" \
    --out "$WORK/runs/start" --device "$DEVICE"
fi
if [[ -n ${PARALLEL:-} ]]; then
  run without "$DATA" >"$WORK/runs/without.log" 2>&1 &
  first=$!
  run with "$DATA,$WORK/auto_shards" >"$WORK/runs/with.log" 2>&1 &
  second=$!
  wait $first && wait $second
else
  run without "$DATA"
  run with "$DATA,$WORK/auto_shards"
fi

step "compare"
"$PYTHON" -m dogtrain.semi_report --work "$WORK" --iters "$ITERS" --seed "$SEED" --min-p "$MIN_P" \
  --min-cells "$MIN_CELLS" --min-nv "$MIN_NV"
