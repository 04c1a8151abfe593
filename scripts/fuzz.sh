#!/usr/bin/env bash
# Fuzzing campaigns: builds the libFuzzer targets (CMake preset "fuzz": clang-14, ASan + UBSan)
# and runs each (or each named) target for a given time, seeded with its committed corpus.
# See docs/reliability.md, section "Fuzzing".
set -euo pipefail

usage() {
  cat <<'EOF'
Usage: scripts/fuzz.sh [options] [TARGET...]

Builds the fuzz preset (build/fuzz) and runs every fuzz target, or the named ones, for a fixed
time each. The committed corpus is the read-only seed; new corpus entries go to a scratch
directory, crash/leak/timeout/oom artefacts to a findings directory. At the end one line per
target: executions, exec/s, coverage (cov = edges, ft = features), corpus entries, findings.

Options:
  -t, --time SECONDS     run time per target (default 300)
  -j, --parallel N       targets run at once, one core each (default 1)
  -o, --out DIR          scratch root (default out/fuzz): DIR/corpus/<target>/ new entries,
                         DIR/findings/<target>/ artefacts, DIR/logs/<target>.log full output
      --merge            after the run, write the minimised union of the committed and the new
                         corpus to DIR/merged/<target>/ (to choose entries worth committing)
      --no-build         use the binaries already in build/fuzz
      --list             print the targets and their committed corpus directories, then exit
  -h, --help             this text

Extra libFuzzer flags can be passed through FUZZ_FLAGS, e.g. FUZZ_FLAGS='-max_len=65536'.
Reproduce a finding:  build/fuzz/fuzz/<target> DIR/findings/<target>/crash-<sha1>
Exit status: 0 when no target produced a finding, 1 otherwise, 2 for usage errors.
EOF
}

ROOT="$(cd "$(dirname "$0")/.." && pwd)"
BUILD="$ROOT/build/fuzz"
TIME=300
PARALLEL=1
OUT="$ROOT/out/fuzz"
MERGE=0
BUILD_FIRST=1
LIST=0
TARGETS=()
PY=/usr/bin/python3
[[ -x "$PY" ]] || PY=python3

while [[ $# -gt 0 ]]; do
  case "$1" in
    -t|--time) TIME="$2"; shift 2 ;;
    -j|--parallel) PARALLEL="$2"; shift 2 ;;
    -o|--out) OUT="$(mkdir -p "$2" && cd "$2" && pwd)"; shift 2 ;;
    --merge) MERGE=1; shift ;;
    --no-build) BUILD_FIRST=0; shift ;;
    --list) LIST=1; shift ;;
    -h|--help) usage; exit 0 ;;
    -*) echo "fuzz.sh: unknown option $1" >&2; usage >&2; exit 2 ;;
    *) TARGETS+=("$1"); shift ;;
  esac
done
[[ "$TIME" =~ ^[0-9]+$ && "$PARALLEL" =~ ^[1-9][0-9]*$ ]] || { usage >&2; exit 2; }

if [[ ! -f "$BUILD/build.ninja" ]]; then
  if [[ $BUILD_FIRST -eq 0 ]]; then echo "fuzz.sh: $BUILD is not configured" >&2; exit 2; fi
  (cd "$ROOT" && cmake --preset fuzz >/dev/null)
fi

# The targets and their corpora come from CMake (dog_fuzzer() registers one CTest case
# fuzz_replay.<target> per target whose last argument is the committed corpus directory).
# ctest names the cases without building anything, but it reports a case's command only once
# the executable exists, so the named targets are built before their corpora are read.
mapfile -t NAMES < <(ctest --test-dir "$BUILD" -L fuzz -N | sed -n 's/.*fuzz_replay\.\([A-Za-z0-9_]*\).*/\1/p')
if [[ ${#TARGETS[@]} -eq 0 ]]; then TARGETS=("${NAMES[@]}"); fi
for t in "${TARGETS[@]}"; do
  [[ " ${NAMES[*]} " == *" $t "* ]] || { echo "fuzz.sh: unknown target $t (see --list)" >&2; exit 2; }
done
if [[ $BUILD_FIRST -eq 1 && $LIST -eq 0 ]]; then
  cmake --build "$BUILD" -j "${JOBS:-$(nproc)}" --target "${TARGETS[@]}"
fi
mapfile -t ALL < <(ctest --test-dir "$BUILD" -L fuzz --show-only=json-v1 | "$PY" -c '
import json, sys
for t in json.load(sys.stdin)["tests"]:
    if "command" in t:
        print(t["name"].split(".", 1)[1], t["command"][-1])
')
declare -A CORPUS=()
for line in "${ALL[@]}"; do CORPUS["${line%% *}"]="${line#* }"; done
if [[ $LIST -eq 1 ]]; then
  for t in "${NAMES[@]}"; do echo "$t ${CORPUS[$t]:-(not built yet)}"; done
  exit 0
fi
for t in "${TARGETS[@]}"; do
  [[ -n "${CORPUS[$t]:-}" ]] || { echo "fuzz.sh: $t was not built ($BUILD)" >&2; exit 2; }
done

# UBSan reports are findings too: stop at the first one so libFuzzer saves the input.
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:abort_on_error=1:print_stacktrace=1}"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"

run_target() {
  local t="$1" bin="$BUILD/fuzz/$1"
  mkdir -p "$OUT/corpus/$t" "$OUT/findings/$t" "$OUT/logs"
  # First directory: where new entries are written; the committed corpus is only read.
  # shellcheck disable=SC2086
  "$bin" -max_total_time="$TIME" -print_final_stats=1 -timeout=25 -rss_limit_mb=2560 \
    -artifact_prefix="$OUT/findings/$t/" ${FUZZ_FLAGS:-} \
    "$OUT/corpus/$t" "${CORPUS[$t]}" >"$OUT/logs/$t.log" 2>&1 || true
  if [[ $MERGE -eq 1 ]]; then
    rm -rf "$OUT/merged/$t" && mkdir -p "$OUT/merged/$t"
    "$bin" -merge=1 "$OUT/merged/$t" "${CORPUS[$t]}" "$OUT/corpus/$t" \
      >"$OUT/logs/$t.merge.log" 2>&1 || true
  fi
}

summary() {
  local t="$1" log="$OUT/logs/$1.log"
  local execs rate cov ft corp findings
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
  ft=$(grep -o 'ft: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
  corp=$(grep -o 'corp: [0-9]*/[0-9]*[a-zA-Z]*' "$log" | tail -1 | cut -d' ' -f2)
  findings=$(find "$OUT/findings/$t" -type f | wc -l)
  printf '%-34s %12s %8s %7s %7s %14s %9s\n' "$t" "${execs:-?}" "${rate:-?}" "${cov:-?}" \
    "${ft:-?}" "${corp:-?}" "$findings"
}

echo "fuzz.sh: ${#TARGETS[@]} target(s), ${TIME}s each, $PARALLEL at a time; output in $OUT"
running=0
for t in "${TARGETS[@]}"; do
  echo "fuzz.sh: start $t (corpus ${CORPUS[$t]#"$ROOT"/})"
  run_target "$t" &
  running=$((running + 1))
  if [[ $running -ge $PARALLEL ]]; then wait -n; running=$((running - 1)); fi
done
wait

printf '\n%-34s %12s %8s %7s %7s %14s %9s\n' target executions exec/s cov ft corpus findings
status=0
for t in "${TARGETS[@]}"; do
  summary "$t"
  if [[ -n "$(find "$OUT/findings/$t" -type f)" ]]; then
    status=1
    find "$OUT/findings/$t" -type f -printf '  finding: %p\n'
    grep -m1 -E 'ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error:|invariant violated' \
      "$OUT/logs/$t.log" | sed 's/^/  /' || true
  fi
done
exit $status
