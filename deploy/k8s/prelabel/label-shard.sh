#!/bin/sh
# One shard of the prelabel Job: labels the recordings of recordings.txt whose line number n
# (from 0) has n % SHARDS == JOB_COMPLETION_INDEX. Uses the documented CLI
#   dogctl label RECORDING --server ADDR --format coco --out DIR
# Exit status: non-zero when any recording of this shard failed (the Job retries the shard).
set -eu
: "${JOB_COMPLETION_INDEX:?set by the Indexed Job}"
: "${SHARDS:?number of completions}"
: "${DOG_SERVER:?gRPC target of dogserve}"
DATA=${DATA:-/data}
LIST=${LIST:-/etc/dogserve-prelabel/recordings.txt}
failed=0
n=0
while IFS= read -r recording || [ -n "$recording" ]; do
  case $recording in ''|'#'*) continue ;; esac
  if [ $((n % SHARDS)) -eq "$JOB_COMPLETION_INDEX" ]; then
    out="$DATA/labels/$(basename "$recording" .dogrec)"
    mkdir -p "$out"
    echo "shard $JOB_COMPLETION_INDEX/$SHARDS: $recording -> $out"
    if ! dogctl label "$DATA/$recording" --server "$DOG_SERVER" --format coco --out "$out"; then
      echo "shard $JOB_COMPLETION_INDEX: $recording failed" >&2
      failed=1
    fi
  fi
  n=$((n + 1))
done < "$LIST"
exit "$failed"
