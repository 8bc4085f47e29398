#!/usr/bin/env bash
# The processes evaluator's chunks end to end: a checkout of another commit (BASE, e.g. a worktree of 635fd96,
# gaframe 0.3.4's consecutive chunks) and this one, alternately, PAIRS times, on 2 workers; prints each
# pair's seconds and this checkout's over BASE's. The histories must be identical (it checks).
#   git worktree add /tmp/base 635fd96 && bash benchmarks/processes_chunks.sh /tmp/base [PAIRS]
set -eu
base=$(cd "$1" && pwd)
pairs=${2:-5}
here=$(cd "$(dirname "$0")/.." && pwd)
python="$here/.venv/bin/python"
out=$(mktemp -d)
old_path=$(echo "$base" "$base"/plugins/* | tr ' ' ':')
args=(run --env vehicle --rollout reference --evaluator processes --set evaluator.workers=2 --population 200
      --set course=pillars,chicane,hairpin --set laps=5 --seed 2 --generations 8 --quiet)
seconds() { local s e; s=$(date +%s.%N); "$@" >/dev/null 2>&1; e=$(date +%s.%N); echo "$e - $s" | bc; }
for i in $(seq "$pairs"); do
  old=$(PYTHONPATH="$old_path" seconds "$python" -m gaframe "${args[@]}" --out "$out/old$i")
  new=$(seconds "$python" -m gaframe "${args[@]}" --out "$out/new$i")
  cmp -s <(cut -d, -f1-5 "$out/old$i/history.csv") <(cut -d, -f1-5 "$out/new$i/history.csv") \
    || { echo "pair $i: the histories differ ($out)"; exit 1; }
  echo "pair $i: base $old s, this checkout $new s, ratio $(echo "scale=3; $new / $old" | bc)"
done
rm -rf "$out"
