#!/usr/bin/env bash
# The default world through `worldsmith submit --wait` on a one-node Slurm
# cluster (scripts/local-slurm.sh) gives the one-machine build's files byte
# for byte; with one tile job cancelled, the merge refuses naming it, and
# submitting again runs only that tile and the merge, to the same bytes.
# Usage: slurm_test.sh WORLDSMITH SOURCE_DIR
set -euo pipefail
bin=$1
src=$2
fail() { echo "FAIL: $*" >&2; exit 1; }
[ "$(id -u)" = 0 ] || fail "needs root to run the one-node cluster"

started=0
if ! "$src/scripts/local-slurm.sh" status >/dev/null 2>&1; then
  "$src/scripts/local-slurm.sh" start
  started=1
fi
tmp=$(mktemp -d /tmp/worldsmith-slurm-XXXXXX)
cleanup() {
  rm -rf "$tmp"
  if [ "$started" = 1 ]; then "$src/scripts/local-slurm.sh" stop >/dev/null || true; fi
}
trap cleanup EXIT

# The pack's files (not the manifest, whose stage timings differ, nor the
# viewer's copy of it) with their SHA-256, then the manifest less its
# timings (every field named for seconds).
fingerprint() {
  (cd "$1" && find . -path ./jobs -prune -o -type f ! -name manifest.json ! -path ./viewer/pack.js \
    ! -name '.worldsmith*' -print | LC_ALL=C sort | xargs sha256sum)
  node -e 'const strip = (v) => { if (v && typeof v === "object") for (const k of Object.keys(v))
      if (/second/.test(k)) delete v[k]; else strip(v[k]); return v; };
    console.log(JSON.stringify(strip(JSON.parse(require("fs").readFileSync(process.argv[1])))));' "$1/manifest.json"
}

"$bin" build -o "$tmp/one" -q
fingerprint "$tmp/one" >"$tmp/one.txt"
[ "$(wc -l <"$tmp/one.txt")" -gt 50 ] || fail "the one-machine build wrote too few files"

submit() { "$bin" submit -o "$1" --scheduler slurm --tile-size 504 --mem 2000 "${@:2}"; }

# 1. Sixteen tile jobs, two at a time.
submit "$tmp/farm" --max-parallel 2 --wait 2>"$tmp/farm.log" || { cat "$tmp/farm.log"; fail "submit --wait failed"; }
grep -q "submitted 16 tile jobs" "$tmp/farm.log" || fail "expected 16 tile jobs: $(cat "$tmp/farm.log")"
fingerprint "$tmp/farm" >"$tmp/farm.txt"
diff "$tmp/one.txt" "$tmp/farm.txt" >/dev/null || fail "the cluster's pack differs: $(diff "$tmp/one.txt" "$tmp/farm.txt" | cut -c1-200 | head -5)"
echo "ok: 16 tile jobs on Slurm give the one-machine build's $(wc -l <"$tmp/one.txt") files"

# 2. Tile 5 cancelled before it runs: the merge job never starts, `merge` refuses naming the tile.
submit "$tmp/cut" 2>"$tmp/cut.log"
array=$(sed -n 's/.* as array \([0-9]*\).*/\1/p' "$tmp/cut.log")
merge=$(sed -n 's/.*the merge job \([0-9]*\).*/\1/p' "$tmp/cut.log")
[ -n "$array" ] && [ -n "$merge" ] || fail "no job ids in: $(cat "$tmp/cut.log")"
scancel "${array}_5"
for _ in $(seq 240); do
  [ -z "$(squeue -h -j "$array,$merge" 2>/dev/null)" ] && break
  sleep 0.5
done
[ -z "$(squeue -h -j "$array,$merge" 2>/dev/null)" ] || fail "jobs still queued after 2 min"
set +e
refused=$("$bin" merge "$tmp/cut" -q 2>&1)
status=$?
set -e
[ "$status" = 2 ] || fail "merge with tile 5 cancelled: exit $status, expected 2: $refused"
grep -qF "tiles not done: 5 (core [504, 504, 1008, 1008])" <<<"$refused" || fail "merge did not name tile 5: $refused"
[ ! -e "$tmp/cut/manifest.json" ] || fail "a refused merge wrote a manifest"
echo "ok: merge refuses the cancelled tile: $refused"

# 3. Submitting again runs only tile 5 and the merge.
submit "$tmp/cut" --wait 2>"$tmp/again.log" || { cat "$tmp/again.log"; fail "the second submit failed"; }
grep -q "submitted 1 tile job as array" "$tmp/again.log" || fail "expected one tile job: $(cat "$tmp/again.log")"
! grep -q "global job" "$tmp/again.log" || fail "the global job ran again: $(cat "$tmp/again.log")"
fingerprint "$tmp/cut" >"$tmp/cut.txt"
diff "$tmp/one.txt" "$tmp/cut.txt" >/dev/null || fail "the resubmitted pack differs"
echo "ok: resubmitting tile 5 completes the world unchanged"
