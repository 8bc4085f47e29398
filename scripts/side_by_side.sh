#!/usr/bin/env bash
# Benchmarks of an older commit and of this checkout, alternately, in one sitting.
#
#   bash scripts/side_by_side.sh BASE [BENCHMARK ...]     # default: cold_start time_to_solve bookkeeping
#
# BASE (a commit, e.g. 218955b) is checked out in a worktree of its own under a temporary folder and
# played through this checkout's .venv with PYTHONPATH pointing at it (its kernel and its plugins;
# the installed distributions' entry points name modules, which PYTHONPATH finds first), from a folder
# outside both checkouts. Each benchmark runs twice a side, BASE first, each side's own copy of the
# benchmark script. Prints each run's medians, table rows and RESULT line; nothing is written in
# either checkout.
set -euo pipefail
cd "$(dirname "$0")/.."
here=$(pwd)
base=${1:?usage: bash scripts/side_by_side.sh BASE [BENCHMARK ...]}
shift
benchmarks=("$@")
[ ${#benchmarks[@]} -gt 0 ] || benchmarks=(cold_start time_to_solve bookkeeping)
py="$here/.venv/bin/python"
[ -x "$py" ] || { echo "error: run bash scripts/setup first" >&2; exit 2; }
scratch=$(mktemp -d)
trap 'git -C "$here" worktree remove --force "$scratch/base" >/dev/null 2>&1 || true; rm -rf "$scratch"' EXIT
git worktree add --detach "$scratch/base" "$base" >/dev/null 2>&1 ||
  { echo "error: cannot check out $base" >&2; exit 2; }
base_path="$scratch/base"
for plugin in "$scratch"/base/plugins/*/; do base_path="$base_path:${plugin%/}"; done
keep="median of|RESULT|^game|^vehicle|^maze|^platformer|its loop|of which|^ *bits|^ *[0-9]+ |Error|error:"
declare -A args=([cold_start]="--rounds 5" [time_to_solve]="--seeds 5" [bookkeeping]="--rounds 5")
mkdir -p "$scratch/work"
cd "$scratch/work"
for bench in "${benchmarks[@]}"; do
  for round in 1 2; do
    echo "=== $bench, $base, round $round"
    # (a benchmark whose lines the pattern misses must not end the comparison: grep's status is not ours)
    PYTHONPATH="$base_path" "$py" "$scratch/base/benchmarks/$bench.py" ${args[$bench]:-} 2>&1 | { grep -E "$keep" || true; }
    echo "=== $bench, this checkout, round $round"
    PYTHONPATH="" "$py" "$here/benchmarks/$bench.py" ${args[$bench]:-} 2>&1 | { grep -E "$keep" || true; }
  done
done
