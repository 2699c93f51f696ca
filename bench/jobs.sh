#!/usr/bin/env bash
# A world as jobs, timed job by job (docs/distributed.md): plan, the global
# job, every tile job, the merge, each under /usr/bin/time (wall seconds and
# peak memory), beside a one-machine build of the same spec. With a Slurm
# cluster up (scripts/local-slurm.sh start), also `submit --wait` end to end.
#   bash bench/jobs.sh [BUILD_DIR] [SPEC|-] [TILE_QUADS] [TILES]
# SPEC "-" is the default world; TILES limits the tile jobs run (a sample of
# a big world: its merge is then not run).
set -euo pipefail
build=${1:-build}
spec=${2:--}
tile=${3:-504}
limit=${4:-}
bin=$(cd "$build" && pwd)/worldsmith
here=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
args=()
[ "$spec" != - ] && args=("$spec")

timed() {  # label, command...: prints "label wall_s peak_MB"
  local label=$1; shift
  /usr/bin/time -f "%e %M" -o "$work/t" "$@" >/dev/null
  awk -v l="$label" '{printf "%-16s %7.2f s %7.0f MB\n", l, $1, $2/1024}' "$work/t"
}

echo "== $(nproc) cores, $(free -g | awk '/Mem:/ {print $2}') GiB; spec ${spec/-/the default world}, tiles of $tile quads"
"$bin" plan "${args[@]}" -o "$work/pack" --tile-size "$tile" >/dev/null
tiles=$(node -e 'console.log(JSON.parse(require("fs").readFileSync(process.argv[1])).tiles.length)' "$work/pack/jobs/plan.json")
echo "$tiles tile jobs"
timed global "$bin" run "$work/pack" --stage global -q
n=${limit:-$tiles}
for t in $(seq 0 $((n - 1))); do timed "tile $t" "$bin" run "$work/pack" --tile "$t" -q; done
if [ -z "$limit" ]; then
  timed merge "$bin" merge "$work/pack" -q
  timed "one build" "$bin" build "${args[@]}" -o "$work/one" -q
  if "$here/scripts/local-slurm.sh" status >/dev/null 2>&1; then
    timed "submit --wait" "$bin" submit "${args[@]}" -o "$work/farm" --scheduler slurm --tile-size "$tile" \
      --mem 2000 --wait -q
  fi
fi
