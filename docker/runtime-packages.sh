#!/usr/bin/env bash
# Prints the Debian/Ubuntu packages that provide the shared libraries the given executables link
# directly (DT_NEEDED; apt installs what those need), one per line, sorted: what the slim runtime
# stage of an image must install. Runs in the build stage, where those packages (the runtime
# halves of the -dev packages) are installed.
#   docker/runtime-packages.sh [--exclude REGEX] BINARY...
# --exclude drops packages matching REGEX (e.g. CUDA libraries the runtime base image has).
set -euo pipefail
exclude='^$'
if [[ ${1:-} == --exclude ]]; then
  exclude=$2
  shift 2
fi
[[ $# -gt 0 ]] || { echo "usage: $0 [--exclude REGEX] BINARY..." >&2; exit 2; }

libs=$(for bin in "$@"; do
  if ldd "$bin" | grep -q 'not found'; then
    echo "runtime-packages: $bin has unresolved libraries:" >&2
    ldd "$bin" | grep 'not found' >&2
    exit 1
  fi
  # Only the libraries the binary names itself (DT_NEEDED); apt brings their dependencies.
  needed=" $(readelf -d "$bin" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p' | tr '\n' ' ') "
  ldd "$bin" | awk -v needed="$needed" \
    '$2 == "=>" && $3 ~ /^\// && index(needed, " " $1 " ") {print $3}'
done | sort -u)

# One dpkg query for every spelling of every path (a query per library is slow): with merged
# /usr, dpkg may know a library under /lib or /usr/lib, or only under its real name.
spellings() { printf '%s\n' "$1" "/usr${1#/usr}" "${1#/usr}" "$(readlink -f "$1")"; }
declare -A owner=()
while IFS= read -r line; do
  owner[${line#*: }]=${line%%: *}
done < <(for lib in $libs; do spellings "$lib"; done | sort -u | xargs dpkg-query -S 2>/dev/null \
           | grep -v '^diversion' || true)
for lib in $libs; do
  pkg=
  for candidate in $(spellings "$lib"); do
    pkg=${owner[$candidate]:-}
    [[ -n $pkg ]] && break
  done
  if [[ -z $pkg ]]; then
    echo "runtime-packages: no package owns $lib" >&2
    exit 1
  fi
  echo "${pkg%%:*}"
done | sort -u | grep -Ev -- "$exclude" || true
