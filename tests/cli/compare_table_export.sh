#!/usr/bin/env bash
# drc compare, drc table and drc export end to end on a small sweep: verdicts and the
# regression gate on samples scaled by known factors, matching by fields, several --filters, CSV
# that Python's csv module reads, and one-line refusals of bad input. No timing claim is tested
# (those belong in results files): only what the statistics must say about known data.
# Usage: compare_table_export.sh DRC_BINARY
set -euo pipefail
DRC=$1
PY=/usr/bin/python3
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cat > "$dir/cfg.json" <<JSON
{"experiment": "cte", "output": "$dir/a.json",
 "setup": {"scenes": ["c60"]},
 "sweep": {"kernels": ["fr_ray", "full_scan"], "dims": 16, "views": [[3, 5, 7], [-2, 1, 4]],
           "threads": [1, 2]},
 "timing": {"repetitions": 6}, "verify": false}
JSON
"$DRC" run "$dir/cfg.json" --quiet 2>/dev/null

# syn = A with known samples (1 ms x 1.00..1.05), slow = syn x3, fast = syn x0.3: the verdicts and
# the gate are certain.
$PY - "$dir" <<'PYEOF'
import json, sys
d = sys.argv[1]
a = json.load(open(f"{d}/a.json"))
for rec in a["cases"]:
    rec["time"]["all_s"] = [1e-3 * (1 + 0.01 * i) for i in range(6)]
    rec["time"]["median_s"] = 1.025e-3
json.dump(a, open(f"{d}/syn.json", "w"))
for name, f in (("slow", 3.0), ("fast", 0.3), ("slow10", 1.1)):
    b = json.loads(json.dumps(a))
    for rec in b["cases"]:
        rec["time"]["all_s"] = [x * f for x in rec["time"]["all_s"]]
        rec["time"]["median_s"] *= f
    json.dump(b, open(f"{d}/{name}.json", "w"))
# Records of 5 rounds x 3 repetitions whose rounds drift: B's rounds sit 0.05 above A's (round
# medians 1.00..1.08 against 1.05..1.13, interleaved: U = 22 of 25, exact p 14/252), each
# round's samples 0.1 % apart. Pooled, the 15 samples look significantly slower; per round (the
# replicates) they are not. x3 is slower either way. A 3-round record cannot reach alpha per
# round; a short one is not 5 rounds.
def with_rounds(name, src, medians, rounds, reps=3, cut=0):
    b = json.loads(json.dumps(src))
    for rec in b["cases"]:
        rec["time"]["rounds"] = rounds
        rec["case"]["timing"]["repetitions"] = reps
        s = [1e-3 * m * (1 + 0.001 * i) for m in medians for i in range(reps)]
        rec["time"]["all_s"] = s[:len(s) - cut]
    json.dump(b, open(f"{d}/{name}.json", "w"))
for name, med, r, cut in (("ra", [1.00, 1.02, 1.04, 1.06, 1.08], 5, 0),
                          ("rb", [1.05, 1.07, 1.09, 1.11, 1.13], 5, 0),
                          ("rslow", [3.00, 3.06, 3.12, 3.18, 3.24], 5, 0),
                          ("r3", [1.00, 1.02, 1.04], 3, 0),
                          ("rshort", [1.00, 1.02, 1.04, 1.06, 1.08], 5, 6)):
    with_rounds(name, a, med, r, cut=cut)
old = json.loads(json.dumps(a)); old["schema_version"] = 1
json.dump(old, open(f"{d}/old.json", "w"))
other = json.loads(json.dumps(a))
for rec in other["cases"]:
    rec["id"] += "|other"
json.dump(other, open(f"{d}/other.json", "w"))
PYEOF

"$DRC" compare "$dir/a.json" "$dir/a.json" >"$dir/same.txt"
grep -q "8 cases compared.*0 faster, 0 slower, 8 no significant difference" "$dir/same.txt" || {
  echo "A against itself:"; cat "$dir/same.txt"; exit 1; }
"$DRC" compare "$dir/syn.json" "$dir/slow.json" >"$dir/slow.txt"
grep -q "0 faster, 8 slower" "$dir/slow.txt" || { cat "$dir/slow.txt"; exit 1; }
grep -q "geometric mean of B/A 3.000" "$dir/slow.txt" || { cat "$dir/slow.txt"; exit 1; }
grep -q "Note: 8 of the 8 verdicts say slower" "$dir/slow.txt" || { echo "no drift note"; cat "$dir/slow.txt"; exit 1; }
grep -q "Note:" "$dir/same.txt" && { echo "a drift note without verdicts"; cat "$dir/same.txt"; exit 1; }
grep -q "| 3.000 | \[2.9[0-9]*, 3.0[0-9]*\] | 0.00216 | slower" "$dir/slow.txt" || { echo "no ratio interval"; cat "$dir/slow.txt"; exit 1; }
set +e
"$DRC" compare "$dir/syn.json" "$dir/slow.json" --fail-if-slower 10 --quiet >/dev/null 2>"$dir/gate.err"
rc=$?
set -e
[[ $rc -eq 1 ]] || { echo "--fail-if-slower 10 on a 3x slowdown exited $rc"; exit 1; }
grep -q "regression: 8 cases" "$dir/gate.err" || { cat "$dir/gate.err"; exit 1; }
"$DRC" compare "$dir/syn.json" "$dir/fast.json" --fail-if-slower 10 --quiet >"$dir/fast.txt"
grep -q "8 faster, 0 slower" "$dir/fast.txt" || { cat "$dir/fast.txt"; exit 1; }
# The noise threshold: 10 % slower with disjoint samples is significant; its interval lies within
# [1.1 / 1.05, 1.155 / 1.0], so it is "slower" outside a 2 % band and within a 20 % one.
"$DRC" compare "$dir/syn.json" "$dir/slow10.json" --noise-threshold 2 >"$dir/n2.txt"
grep -q "0 faster, 8 slower" "$dir/n2.txt" || { cat "$dir/n2.txt"; exit 1; }
"$DRC" compare "$dir/syn.json" "$dir/slow10.json" --noise-threshold 20 >"$dir/n20.txt"
grep -q "0 faster, 0 slower, 8 no significant difference" "$dir/n20.txt" || { cat "$dir/n20.txt"; exit 1; }
grep -q "within the 20% noise threshold" "$dir/n20.txt" || { cat "$dir/n20.txt"; exit 1; }
grep -q "8 significant changes within it" "$dir/n20.txt" || { cat "$dir/n20.txt"; exit 1; }
"$DRC" compare "$dir/syn.json" "$dir/slow.json" --noise-threshold 20 >"$dir/n20s.txt"
grep -q "0 faster, 8 slower" "$dir/n20s.txt" || { cat "$dir/n20s.txt"; exit 1; }
# Rounds are the replicates: drifting rounds are no verdict per round, a pooled false alarm per
# sample; x3 is slower with the smallest p of 5 against 5 (2/252); too few rounds fall back or
# are refused with --unit rounds.
"$DRC" compare "$dir/ra.json" "$dir/rb.json" >"$dir/rab.txt"
grep -q "0 faster, 0 slower, 8 no significant difference" "$dir/rab.txt" || { cat "$dir/rab.txt"; exit 1; }
grep -q "per-round medians for 8 of the 8 pairs" "$dir/rab.txt" || { cat "$dir/rab.txt"; exit 1; }
grep -q "(n=5 rounds) | 1.0[0-9]* (n=5 rounds) | 1.0" "$dir/rab.txt" || { cat "$dir/rab.txt"; exit 1; }
"$DRC" compare "$dir/ra.json" "$dir/rb.json" --unit samples >"$dir/rabs.txt"
grep -q "0 faster, 8 slower" "$dir/rabs.txt" || { cat "$dir/rabs.txt"; exit 1; }
grep -q "per-round" "$dir/rabs.txt" && { echo "--unit samples used rounds"; exit 1; }
"$DRC" compare "$dir/ra.json" "$dir/rslow.json" --unit rounds >"$dir/rslow.txt"
grep -q "0 faster, 8 slower" "$dir/rslow.txt" || { cat "$dir/rslow.txt"; exit 1; }
grep -q "| 3.000 | \[2.8[0-9]*, 3.1[0-9]*\] | 0.00794 | slower" "$dir/rslow.txt" || { cat "$dir/rslow.txt"; exit 1; }
"$DRC" compare "$dir/r3.json" "$dir/r3.json" >"$dir/r3.txt"
grep -q "per-round" "$dir/r3.txt" && { echo "3 rounds used as replicates"; cat "$dir/r3.txt"; exit 1; }
# Matching by fields: threads=1 against threads=2 of the same file.
"$DRC" compare "$dir/a.json" "$dir/a.json" --by kernel,scene,dims,view --filter-a threads=1 \
  --filter-b threads=2 >"$dir/by.txt"
grep -q "4 cases compared.*matched by kernel,scene,dims,view" "$dir/by.txt" || { cat "$dir/by.txt"; exit 1; }
grep -q "^| fr_ray | c60 | 16^3 | dir(3,5,7) |" "$dir/by.txt" || { cat "$dir/by.txt"; exit 1; }
# Pairs matched by --by differ on purpose (threads=1 against 2): eight verdicts one way are no drift.
"$DRC" compare "$dir/syn.json" "$dir/slow.json" --by kernel,scene,dims,view,threads >"$dir/by_slow.txt"
grep -q "0 faster, 8 slower" "$dir/by_slow.txt" || { cat "$dir/by_slow.txt"; exit 1; }
grep -q "Note:" "$dir/by_slow.txt" && { echo "a drift note for --by pairs"; cat "$dir/by_slow.txt"; exit 1; }

refuse() {  # refuse EXPECTED_TEXT COMMAND...: non-zero exit, one 'drc: error:' line naming it
  local want=$1; shift
  set +e
  "$@" >"$dir/o" 2>"$dir/e"
  local rc=$?
  set -e
  [[ $rc -ne 0 ]] || { echo "accepted: $*"; exit 1; }
  [[ $(wc -l <"$dir/e") -eq 1 ]] && grep -q "^drc: error: .*$want" "$dir/e" || {
    echo "expected one 'drc: error: ...$want' line from: $*"; cat "$dir/e"; exit 1; }
}
schema=$($PY -c 'import json, sys; print(json.load(open(sys.argv[1]))["schema_version"])' "$dir/a.json")
refuse "schema_version $schema and .* 1" "$DRC" compare "$dir/a.json" "$dir/old.json"
refuse "no case in common" "$DRC" compare "$dir/a.json" "$dir/other.json"
refuse "not a drc results file" "$DRC" compare "$dir/a.json" "$dir/cfg.json"
refuse "not valid JSON" "$DRC" compare "$dir/a.json" "$0"
refuse "cannot open" "$DRC" compare "$dir/a.json" "$dir/missing.json"
refuse "noise-threshold" "$DRC" compare "$dir/a.json" "$dir/a.json" --noise-threshold 100
refuse "two records match" "$DRC" compare "$dir/a.json" "$dir/a.json" --by kernel
refuse "3 rounds in A and 3 in B: the U test of per-round medians cannot reach alpha" \
  "$DRC" compare "$dir/r3.json" "$dir/r3.json" --unit rounds
refuse "9 samples cannot be 5 rounds of case.timing.repetitions 3" \
  "$DRC" compare "$dir/rshort.json" "$dir/ra.json"
refuse "unit" "$DRC" compare "$dir/ra.json" "$dir/ra.json" --unit trials
refuse "expected FIELD=VALUE" "$DRC" table "$dir/a.json" --filter threads
refuse "no record passes" "$DRC" table "$dir/a.json" --filter threads=7
refuse "not a drc results file" "$DRC" export "$dir/cfg.json" --csv

# drc table with two filters: one row, two columns, each cell a median with its interval and n.
"$DRC" table "$dir/a.json" --rows kernel --cols view --filter threads=1 --filter kernel=fr_ray >"$dir/t.md"
[[ $(grep -c "^| fr_ray |" "$dir/t.md") -eq 1 ]] || { cat "$dir/t.md"; exit 1; }
grep -q "^| fr_ray | [0-9.e-]* \[[0-9.e-]*, [0-9.e-]*\] n=6 ~\? \?|" "$dir/t.md" || { cat "$dir/t.md"; exit 1; }
grep -q "in ms .*threads=1; kernel=fr_ray" "$dir/t.md" || { cat "$dir/t.md"; exit 1; }
! grep -q full_scan "$dir/t.md" || { echo "filter let full_scan through"; exit 1; }

# drc export --csv: one row per case, read back by Python's csv module.
"$DRC" export "$dir/a.json" --csv --out "$dir/a.csv"
$PY - "$dir/a.csv" "$dir/a.json" <<'PYEOF'
import csv, json, sys
rows = list(csv.DictReader(open(sys.argv[1], newline="")))
doc = json.load(open(sys.argv[2]))
assert len(rows) == len(doc["cases"]) == 8, len(rows)
for r, rec in zip(rows, doc["cases"]):
    assert r["id"] == rec["id"]
    assert int(r["n"]) == 6 and abs(float(r["median_s"]) - rec["time"]["median_s"]) < 1e-9
    assert float(r["ci_lo_s"]) <= float(r["median_s"]) <= float(r["ci_hi_s"])
    assert r["view"] in ("dir(3,5,7)", "dir(-2,1,4)") and r["dims"] == "16^3"
    assert r["git_commit"] == doc["contexts"][rec["context"]]["git_commit"]
    assert r["noisy"] in ("true", "false")
print(f"csv: {len(rows)} rows, {len(rows[0])} columns")
PYEOF
# tools/plot_runtime.py on known speedups: 3x with 2 threads is impossible (named on stderr, not
# plotted); 1.5x is a result (no such line).
for factor in 3.0 1.5; do
  $PY - "$dir/a.json" "$dir/speed.json" "$factor" <<'PYEOF'
import json, sys
doc = json.load(open(sys.argv[1]))
for rec in doc["cases"]:
    t = 1e-3 / (float(sys.argv[3]) if rec["threads_used"] == 2 else 1.0)
    rec["time"].update(median_s=t, min_s=t, max_s=t, all_s=[t] * 6)
json.dump(doc, open(sys.argv[2], "w"))
PYEOF
  $PY "$(dirname "$0")/../../tools/plot_runtime.py" "$dir/speed.json" "$dir/plot" 2> "$dir/plot.err" >/dev/null
  test -s "$dir/plot_threads.png"
  n=$(grep -c "impossible speedup" "$dir/plot.err" || true)
  if [ "$factor" = 3.0 ]; then
    [ "$n" = 2 ] || { echo "plot_runtime: expected 2 impossible speedups (fr_ray, full_scan), got $n" >&2; cat "$dir/plot.err" >&2; exit 1; }
    grep -q "impossible speedup 3.00x of fr_ray with 2 threads at 16^3" "$dir/plot.err"
  else
    [ "$n" = 0 ] || { echo "plot_runtime: a 1.5x speedup with 2 threads was called impossible" >&2; exit 1; }
  fi
  rm -f "$dir/plot_threads.png"
done
echo "compare, table, export: verdicts, gate, rounds as replicates, --by, filters, csv and refusals; plot_runtime flags impossible speedups"
