#!/usr/bin/env bash
# The benchmarks behind docs/PERFORMANCE.md: noise kernels and the terrain stage
# (Google Benchmark, medians of 5), then whole `worldsmith build` runs of the
# 4033 x 4033 world (median wall time and peak memory of 3), the mesher on a
# 4097 x 4097 fBm against hmm (HMM=path) and glTF-Transform, and `worldsmith qa`
# over a generated library of 1000 files against the Khronos glTF-Validator (bench/qa.sh).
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

echo "== whole build of the default world: three roads, four species (3 runs)"
for i in 1 2 3; do
  /usr/bin/time -f "%e %M" -o "$work/dtime$i" "$build/worldsmith" build -o "$work/default" --quiet
  python3 -c "import json; m=json.load(open('$work/default/manifest.json')); print(' '.join(f\"{s['name']}={s['seconds']:.3f}s\" for s in m['stages']))"
  python3 -c "import json; s=json.load(open('$work/default/manifest.json'))['scatter']; print(f\"  scatter: {s['instances']} instances, {s['ground_rays']} ground rays at {s['ground_rays_per_second']/1e6:.2f} M/s, {s['collision_rays']} edge casts, ground scene {s['ground_triangles']} triangles built in {s['ground_build_seconds']:.2f} s\")"
done
sort -n "$work"/dtime* | awk 'NR==2 {printf "median wall %.2f s, peak memory %.0f MB\n", $1, $2/1024}'

echo "== whole build of examples/large/four-biotopes-4033.json (3 runs)"
for i in 1 2 3; do
  /usr/bin/time -f "%e %M" -o "$work/time$i" "$build/worldsmith" build "$here/examples/large/four-biotopes-4033.json" \
    -o "$work/out" --quiet
  python3 -c "import json,sys; m=json.load(open('$work/out/manifest.json')); print(' '.join(f\"{s['name']}={s['seconds']:.3f}s\" for s in m['stages']))"
done
sort -n "$work"/time* | awk 'NR==2 {printf "median wall %.2f s, peak memory %.0f MB\n", $1, $2/1024}'

echo "== worldsmith mesh on the 4097 x 4097 fBm heightmap, 1000 m of relief (3 runs, median wall, peak memory)"
"$build/bench/worldsmith_fbm_heightmap" 4097 "$work/fbm4097.png"
mesh_runs() {  # label, then worldsmith mesh arguments
  local label=$1; shift
  for i in 1 2 3; do
    /usr/bin/time -f "%e %M" -o "$work/mt$i" "$build/worldsmith" mesh "$work/fbm4097.png" --z-range 0 1000 -q "$@" > "$work/mesh.out"
  done
  sort -n "$work"/mt? | awk -v l="$label" -v t="$(head -1 "$work/mesh.out" | grep -o '[0-9]* triangles')" \
    'NR==2 {printf "%-28s %s, median wall %.2f s, peak memory %.0f MB\n", l, t, $1, $2/1024}'
  rm -f "$work"/mt?
}
mesh_runs "1 m (LOD0)" --max-error 1 -o "$work/m1.glb"
mesh_runs "5 m (LOD0)" --max-error 5 -o "$work/m5.glb"
mesh_runs "1 m + LODs 4, 16, 64 m" --max-error 1 --lods 4,16,64 -o "$work/chain.glb"
mesh_runs "1 m, 1 thread" --max-error 1 --threads 1 -o "$work/m1t.glb"

# The peer, side by side, when a build of it is given: HMM=/path/to/hmm bash bench/run.sh
if [ -n "${HMM:-}" ]; then
  echo "== hmm (greedy insertion, single-threaded) on the same image; its -e is a fraction of the 1000 m range"
  for e in 0.001 0.005; do
    "$HMM" "$work/fbm4097.png" /dev/null -z 1000 -e $e 2>&1 | grep -E 'triangles|triangulating' | tr '\n' ' '
    /usr/bin/time -f "total %e s, peak %M KB" "$HMM" "$work/fbm4097.png" /dev/null -z 1000 -e $e -q 2>&1 | tail -1
  done
fi

# Draco size against glTF-Transform's `draco` on the very same mesh at the same
# quantisation: the plain mesh is made at the bound the Draco one was meshed to.
gt="$here/tools/node_modules/.bin/gltf-transform"
if [ -x "$gt" ]; then
  echo "== Draco size vs glTF-Transform draco (same mesh, same quantisation bits)"
  for spec in "1 0.9921865 16" "5 4.968745 14"; do
    set -- $spec
    "$build/worldsmith" mesh "$work/fbm4097.png" --z-range 0 1000 -q --max-error "$1" -o "$work/ours.glb" > /dev/null
    "$build/worldsmith" mesh "$work/fbm4097.png" --z-range 0 1000 -q --max-error "$2" --no-draco -o "$work/plain.glb" > /dev/null
    "$gt" draco "$work/plain.glb" "$work/theirs.glb" --quantize-position "$3" --quantize-normal 12 --quantize-texcoord 16 > /dev/null
    echo "$1 m: worldsmith $(stat -c %s "$work/ours.glb") bytes, glTF-Transform $(stat -c %s "$work/theirs.glb") bytes (uncompressed $(stat -c %s "$work/plain.glb"))"
  done
fi

echo "== worldsmith qa of a terrain file of about a million triangles (3 runs, median wall)"
"$build/worldsmith" mesh "$work/fbm4097.png" --z-range 0 1000 -q --max-error 1.35 -o "$work/qa.glb" | head -1
for i in 1 2 3; do
  /usr/bin/time -f "%e %M" -o "$work/qt$i" "$build/worldsmith" qa "$work/qa.glb" -q > /dev/null
done
sort -n "$work"/qt? | awk 'NR==2 {printf "all checks: median wall %.2f s, peak memory %.0f MB\n", $1, $2/1024}'
for i in 1 2 3; do
  /usr/bin/time -f "%e %M" -o "$work/qh$i" "$build/worldsmith" qa "$work/qa.glb" -q --heightmap "$work/fbm4097.png" --z-range 0 1000 > /dev/null
done
sort -n "$work"/qh? | awk 'NR==2 {printf "with --heightmap (true error over 16.8 M samples): median wall %.2f s, peak memory %.0f MB\n", $1, $2/1024}'

echo "== worldsmith qa over a generated asset library against the Khronos glTF-Validator (3 runs each)"
RUNS=${RUNS:-3} bash "$here/bench/qa.sh" "$build"
