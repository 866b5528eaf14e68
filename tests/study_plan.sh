#!/usr/bin/env bash
# A planned study run by real engines: the one-machine study, the same plan through GNU parallel
# and through the Slurm script (as Slurm runs it: one array task per line) give the same
# study.csv in every column that does not measure wall time; jobs are idempotent; a job killed
# halfway leaves no result, --collect names it and exits 1, and re-running completes the study; a
# result copied under another job's name or with a flipped bit is refused, and so is a damaged plan.json.
# Usage: study_plan.sh BIN_DIR SCENES_DIR SOURCE_DIR
set -euo pipefail
bin=$1/softcontact scenes=$2 src=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
knobs=(--duration 0.2 --knobs dt,attenuation --values dt=2,1 --values attenuation=0.25,1 --no-images -q)
scene=$scenes/fig4_two_tumours.json

# The columns that do not measure wall time (ms_*, the deadline columns, and the Pareto flag, which depends on cost).
stable() { /usr/bin/python3 "$src/tests/study_stable.py" "$1"; }

"$bin" study "$scene" "${knobs[@]}" --out "$work/one"
stable "$work/one/study.csv" > "$work/one.csv"
[ "$(wc -l < "$work/one.csv")" -eq 7 ] || fail "expected a header, the reference and 5 rows: $(cat "$work/one.csv")"

# GNU parallel on this machine.
"$bin" study "$scene" "${knobs[@]}" --plan "$work/p"
n=$(wc -l < "$work/p/jobs.txt")
[ "$n" -eq 6 ] || fail "expected 6 jobs (reference, dt 2, the scene's settings, attenuation 0.25, attenuation 1, repeat), found $n"
parallel -j 2 < "$work/p/jobs.txt" 2> "$work/parallel.log" || fail "a job failed: $(cat "$work/parallel.log")"
"$bin" study --collect "$work/p" --no-images -q
stable "$work/p/study.csv" | diff "$work/one.csv" - || fail "GNU parallel's study differs from the one-machine study"
[ -s "$work/p/study.md" ] || fail "no study.md"

# Idempotent: a finished job is not recomputed (its result file is left as it is).
before=$(stat -c '%Y %s' "$work/p/results/job-0002.cbor"; sha256sum < "$work/p/results/job-0002.cbor")
sed -n 2p "$work/p/jobs.txt" | bash 2> "$work/again.log"
grep -q "done already" "$work/again.log" || fail "a finished job ran again: $(cat "$work/again.log")"
[ "$before" = "$(stat -c '%Y %s' "$work/p/results/job-0002.cbor"; sha256sum < "$work/p/results/job-0002.cbor")" ] ||
  fail "a finished job's result changed"

# The Slurm script, each array task as Slurm runs it (SLURM_ARRAY_TASK_ID set, from the submit folder).
"$bin" study "$scene" "${knobs[@]}" --plan "$work/s"
for k in $(seq 1 "$(wc -l < "$work/s/jobs.txt")"); do
  (cd "$work" && SLURM_ARRAY_JOB_ID=42 SLURM_ARRAY_TASK_ID=$k bash "$src/scripts/study.sbatch" "$work/s" 2>> slurm.log) ||
    fail "array task $k failed: $(cat "$work/slurm.log")"
done
"$bin" study --collect "$work/s" --out "$work/s_out" --no-images -q
stable "$work/s_out/study.csv" | diff "$work/one.csv" - || fail "the Slurm array's study differs from the one-machine study"
if SLURM_ARRAY_TASK_ID=99 bash "$src/scripts/study.sbatch" "$work/s" 2> "$work/bad.log"; then fail "task 99 ran"; fi
grep -q "has no line 99" "$work/bad.log" || fail "task 99: $(cat "$work/bad.log")"

# A job killed halfway, by SIGTERM and by SIGKILL: no result file, --collect names it, exit 1.
"$bin" study "$scene" --duration 2 --knobs attenuation --values attenuation=1 --no-images -q --plan "$work/k"
ref_job=$(sed -n 1p "$work/k/jobs.txt")
for sig in TERM KILL; do
  bash -c "exec $ref_job" 2> "$work/kill.log" &
  pid=$!
  sleep 1.5
  kill -0 "$pid" 2> /dev/null || fail "the reference job ended within 1.5 s: nothing was killed halfway"
  kill -"$sig" "$pid"
  if wait "$pid"; then fail "a job killed by SIG$sig exited 0"; fi
  [ -z "$(ls -A "$work/k/results")" ] || fail "SIG$sig left a file: $(ls -A "$work/k/results")"
  if [ $sig = TERM ]; then grep -q "interrupted; no result written" "$work/kill.log" || fail "$(cat "$work/kill.log")"; fi
done
parallel -j 2 < <(tail -n +2 "$work/k/jobs.txt")
if "$bin" study --collect "$work/k" --no-images -q 2> "$work/collect.log"; then fail "--collect exited 0 without the reference"; fi
grep -q "no result for 1 of 4 jobs: 1 (no result)" "$work/collect.log" || fail "collect: $(cat "$work/collect.log")"
[ "$(wc -l < "$work/collect.log")" -eq 1 ] || fail "collect said more than one line: $(cat "$work/collect.log")"
parallel -j 2 < "$work/k/jobs.txt" 2> /dev/null
"$bin" study --collect "$work/k" --no-images -q || fail "collect after re-running the missing job"
[ "$(wc -l < "$work/k/study.csv")" -eq 4 ] || fail "expected a header, the reference and 2 rows"

# A result under another job's name, or with a flipped bit, is refused by --collect (and re-run
# by its job), not read as that job's numbers.
cp "$work/k/results/job-0002.cbor" "$work/k/results/job-0003.cbor"
/usr/bin/python3 - "$work/k/results/job-0001.cbor" <<'PY'
import sys
p = sys.argv[1]
b = bytearray(open(p, "rb").read())
b[len(b) // 2] ^= 0x10  # one bit in the middle of the data
open(p, "wb").write(bytes(b))
PY
if "$bin" study --collect "$work/k" --no-images -q 2> "$work/collect.log"; then fail "--collect read a copied or damaged result"; fi
grep -q "not of this one (a file copied under another name?)" "$work/collect.log" || fail "copied: $(cat "$work/collect.log")"
grep -q "damaged" "$work/collect.log" || fail "flipped bit: $(cat "$work/collect.log")"
parallel -j 2 < "$work/k/jobs.txt" 2> /dev/null
"$bin" study --collect "$work/k" --no-images -q || fail "collect after the refused jobs ran again"
# A damaged plan.json is one line naming what is wrong, exit 2: cut short (where it ends), another
# version, a field missing (its pointer), a setting the scene refuses (the plan's pointer, not
# the scene file's).
cp "$work/k/plan.json" "$work/plan.good"
expect_plan() {  # NAME EXPECTED: run job 2 of the damaged plan
  set +e; "$bin" study --plan "$work/k" --job 2 -q 2> "$work/plan.log"; code=$?; set -e
  [ "$code" = 2 ] || fail "$1: expected exit 2, got $code: $(cat "$work/plan.log")"
  [ "$(wc -l < "$work/plan.log")" -eq 1 ] || fail "$1: expected one line: $(cat "$work/plan.log")"
  grep -qF -- "$2" "$work/plan.log" || fail "$1: expected '$2' in: $(cat "$work/plan.log")"
}
head -c 300 "$work/plan.good" > "$work/k/plan.json"
expect_plan "cut short" "the text ends there, cut short?"
sed 's/"version": 1/"version": 9/' "$work/plan.good" > "$work/k/plan.json"
expect_plan "version" "a study plan of version 9; this softcontact reads version 1"
/usr/bin/python3 - "$work/plan.good" "$work/k/plan.json" fields <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
del j["jobs"][1]["fields"]
json.dump(j, open(sys.argv[2], "w"))
PY
expect_plan "missing field" "plan.json: /jobs/1/fields: expected a value, found none"
/usr/bin/python3 - "$work/plan.good" "$work/k/plan.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
j["jobs"][1]["sets"] = ["/simulation/dt=-0.001"] + j["jobs"][1]["sets"]  # a bad dt edited in
json.dump(j, open(sys.argv[2], "w"))
PY
rm -f "$work/k/results/job-0002.cbor"
expect_plan "bad dt" "plan.json: /jobs/1/sets/0: the scene refuses this plan's setting"
cp "$work/plan.good" "$work/k/plan.json"
echo "study plans: one machine, GNU parallel and the Slurm script agree; kills leave no result; copied or damaged results and damaged plans are refused"
