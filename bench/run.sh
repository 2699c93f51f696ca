#!/usr/bin/env bash
# The benchmarks behind docs/PERFORMANCE.md: noise kernels and the terrain stage
# (Google Benchmark, medians of 5), then whole `worldsmith build` runs of the
# 4033 x 4033 world (median wall time and peak memory of 3).
set -euo pipefail
build=${1:-build}
here=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

echo "== machine"
echo "$(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(free -g | awk '/Mem:/ {print $2}') GiB"
grep -o -m1 -w 'avx512f' /proc/cpuinfo >/dev/null && echo "AVX-512: yes" || echo "AVX-512: no"

echo "== Google Benchmark (median of 5)"
"$build/bench/worldsmith_bench" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true 2>/dev/null |
  grep -E '_median|^Benchmark'

echo "== terrain stage peak memory (2 threads)"
/usr/bin/time -f "max RSS %M KB" "$build/bench/worldsmith_bench" --benchmark_filter='terrain_4033/2' 2>&1 >/dev/null | tail -1

echo "== whole build of examples/large/four-biotopes-4033.json (3 runs)"
for i in 1 2 3; do
  /usr/bin/time -f "%e %M" -o "$work/time$i" "$build/worldsmith" build "$here/examples/large/four-biotopes-4033.json" \
    -o "$work/out" --quiet
  python3 -c "import json,sys; m=json.load(open('$work/out/manifest.json')); print(' '.join(f\"{s['name']}={s['seconds']:.3f}s\" for s in m['stages']))"
done
sort -n "$work"/time* | awk 'NR==2 {printf "median wall %.2f s, peak memory %.0f MB\n", $1, $2/1024}'
