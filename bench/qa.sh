#!/usr/bin/env bash
# `worldsmith qa` over a generated asset library (bench/qa_corpus.cpp: 1000 GLB
# files, about 14 M triangles, closed and open meshes, a quarter Draco, a few
# percent with a known defect) with every default check on, against the Khronos
# glTF-Validator on the same files (bench/validate_all.mjs: one node process,
# file after file). Whole processes, start-up included; RUNS runs of each
# (default 5) after one warm-up, taken in turn (qa, validator, qa, ...) so that
# the ratio is taken pair by pair; median wall seconds (min..max), files/s,
# triangles/s and peak memory. The corpus is made once and kept in
# QA_CORPUS (default: a folder in $TMPDIR, remade when the generator is newer).
#
#   bash bench/qa.sh BUILD_DIR            (RUNS=3 QA_FILES=200 QA_TRIANGLES=3000000 for a short run)
set -euo pipefail
build=${1:-build}
runs=${RUNS:-5}
files=${QA_FILES:-1000}
triangles=${QA_TRIANGLES:-14000000}
seed=${QA_SEED:-1}
here=$(cd "$(dirname "$0")/.." && pwd)
gen="$build/bench/worldsmith_qa_corpus"
ws="$build/worldsmith"
corpus=${QA_CORPUS:-${TMPDIR:-/tmp}/worldsmith-qa-corpus-$files-$triangles-$seed}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
command -v /usr/bin/time >/dev/null || { echo "bench/qa.sh needs GNU time as /usr/bin/time (Debian: apt-get install time)" >&2; exit 2; }

if [ ! -f "$corpus/corpus.json" ] || [ "$gen" -nt "$corpus/corpus.json" ]; then
  rm -rf "$corpus"
  /usr/bin/time -f "%e" -o "$work/gen" "$gen" "$corpus" --files "$files" --triangles "$triangles" --seed "$seed" > /dev/null
  echo "corpus made in $(cat "$work/gen") s: $corpus"
fi
read -r n_files n_tris n_draco n_defects n_bytes < <(python3 -c "
import json; c = json.load(open('$corpus/corpus.json'))
print(c['files'], c['triangles'], c['draco_files'], len(c['defects']), c['bytes'])")
echo "corpus: $n_files files, $n_tris triangles, $n_draco with Draco, $n_defects with a known defect, $((n_bytes / 1048576)) MiB"
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"

# One timed run: label, then the command; "wall user sys maxrss_kb exit" appended to $work/label.
timed() {
  local label=$1; shift
  local rc=0
  /usr/bin/time -f "%e %U %S %M" -o "$work/one" "$@" > "$work/$label.out" 2> "$work/$label.err" || rc=$?
  if [ "$rc" -gt 1 ]; then echo "$label: exit $rc" >&2; tail -5 "$work/$label.err" >&2; exit 1; fi
  echo "$(tail -1 "$work/one") $rc" >> "$work/$label"
}

validator=0
if [ -d "$here/tools/node_modules/gltf-validator" ] && command -v node >/dev/null; then validator=1; fi
qa_all=("$ws" qa "$corpus" -q --json)
qa_one=("$ws" qa "$corpus" -q --json --threads 1)
val=(node "$here/bench/validate_all.mjs" "$corpus")

# Warm-up (the page cache, node's compile cache): not counted.
timed warm "${qa_all[@]}"
if [ "$validator" = 1 ]; then timed warm "${val[@]}"; fi
for _ in $(seq "$runs"); do
  timed qa "${qa_all[@]}"
  if [ "$validator" = 1 ]; then timed validator "${val[@]}"; fi
  timed qa1 "${qa_one[@]}"
done

# median (min..max) of column $2 of file $1
stat() { sort -n -k"$2" "$1" | awk -v k="$2" '{v[NR] = $k} END {m = NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2; printf "%.2f (%.2f..%.2f)", m, v[1], v[NR]}'; }
median() { sort -n | awk '{v[NR] = $1} END {print NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2}'; }
report() {  # label, file
  local wall cpu peak
  wall=$(cut -d' ' -f1 "$2" | median)
  cpu=$(awk '{print $2 + $3}' "$2" | median)
  peak=$(cut -d' ' -f4 "$2" | median)
  awk -v l="$1" -v w="$wall" -v c="$cpu" -v p="$peak" -v f="$n_files" -v t="$n_tris" -v s="$(stat "$2" 1)" -v e="$(cut -d' ' -f5 "$2" | sort -u | xargs)" \
    'BEGIN {printf "%-32s wall %s s, cpu %.2f s, %.0f files/s, %.2f M triangles/s, peak memory %.0f MB (exit %s)\n", l, s, c, f / w, t / w / 1e6, p / 1024, e}'

}
echo "== worldsmith qa, every default check, $runs runs (median, min..max)"
report "qa, $(nproc) threads (all cores)" "$work/qa"
report "qa --threads 1" "$work/qa1"
python3 -c "
import json; r = json.load(open('$work/qa.out'))
f = r['files']; print(f'  qa verdicts: {sum(x[\"passed\"] for x in f)} passed, {sum(not x[\"passed\"] for x in f)} failed of {len(f)}')"
if [ "$validator" = 1 ]; then
  echo "== Khronos glTF-Validator (validateBytes, one node process, sequential), $runs runs"
  report "gltf-validator" "$work/validator"
  echo "  validator totals: $(tail -1 "$work/validator.out")"
  # Pair by pair: run k of qa against run k of the validator.
  paste -d' ' "$work/qa" "$work/validator" | awk '{print $1 / $6}' | median | xargs printf "qa (all cores) / validator wall, median of pairs: %.3f\n"
  paste -d' ' "$work/qa1" "$work/validator" | awk '{print $1 / $6}' | median | xargs printf "qa (1 thread) / validator wall, median of pairs: %.3f\n"
else
  echo "== Khronos glTF-Validator: skipped (make tools installs it; node needed)"
fi
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
