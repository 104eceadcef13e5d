#!/usr/bin/env bash
# Instructions per call (callgrind Ir, repeatable under any load) of the figures issue 14 asks
# for: the law alone per solver and N, the controller step, the plant step. Usage:
#   tests/benchmark/core_counts.sh [BUILD_DIR] [CALLS]     (build/ and 200 by default)
set -euo pipefail
BUILD="${1:-build}"
CALLS="${2:-200}"
count() {
  local out
  out="$(mktemp)"
  valgrind --tool=callgrind --callgrind-out-file="$out" --toggle-collect='*measured*' \
    "$BUILD/bin/core_counts" "$1" "$CALLS" >/dev/null 2>&1
  local total
  total="$(grep -m1 '^summary:' "$out" | awk '{print $2}')"
  rm -f "$out"
  printf '%-22s %12d Ir per call\n' "$1" "$((total / CALLS))"
}
for N in 5 10 20 40; do
  for tracking in 0 1; do
    for solver in 0 1 2; do count "law:$solver:$N:$tracking:0"; done
  done
done
for solver in 0 1 2; do count "law:$solver:10:1:1"; done
for tracking in 0 1; do
  for solver in 0 1 2; do count "step:$solver:0:10:$tracking"; done
  for N in 5 20 40; do count "step:1:0:$N:$tracking"; done
done
count "plant:0"
count "plant:1"
