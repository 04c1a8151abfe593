#!/usr/bin/env bash
# Prints the Debian/Ubuntu packages that provide the shared libraries of the given executables,
# one per line, sorted: what the slim runtime stage of an image must install. Runs in the build
# stage, where those packages (the -dev packages' runtime halves) are installed.
#   docker/runtime-packages.sh [--exclude REGEX] BINARY...
# --exclude drops packages matching REGEX (e.g. CUDA libraries the runtime base image has).
set -euo pipefail
exclude='^$'
if [[ ${1:-} == --exclude ]]; then
  exclude=$2
  shift 2
fi
[[ $# -gt 0 ]] || { echo "usage: $0 [--exclude REGEX] BINARY..." >&2; exit 2; }

owner() {  # package owning a library path; merged /usr means dpkg may know either spelling
  local path=$1 candidate
  for candidate in "$path" "$(readlink -f "$path")" "${path#/usr}" "/usr${path}"; do
    if dpkg-query -S "$candidate" 2>/dev/null | head -n1 | cut -d: -f1; then
      return 0
    fi
  done
  echo "runtime-packages: no package owns $path" >&2
  return 1
}

libs=$(for bin in "$@"; do
  if ldd "$bin" | grep -q 'not found'; then
    echo "runtime-packages: $bin has unresolved libraries:" >&2
    ldd "$bin" | grep 'not found' >&2
    exit 1
  fi
  ldd "$bin" | awk '$2 == "=>" && $3 ~ /^\// {print $3}'
done | sort -u)
for lib in $libs; do
  owner "$lib"
done | sort -u | grep -Ev -- "$exclude" || true
