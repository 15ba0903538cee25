#!/usr/bin/env bash
# drc run --shard I/N and drc merge: a small sweep run unsharded and as 4 shards
# (one of them with fewer cases) merges into the same results file up to timings, noise and
# context indices (each record keeps its own context); bad --shard values and bad merges are refused with one line, a
# non-zero exit, and nothing written. Usage: shard_merge.sh DRC_BINARY
set -euo pipefail
DRC=$1
PY=/usr/bin/python3
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cat > "$dir/cfg.json" <<JSON
{"experiment": "shard_merge", "output": "$dir/out.json",
 "setup": {"scenes": ["c60"]},
 "sweep": {"kernels": ["fr_ray", "full_scan", "dda"], "dims": 20,
           "views": [[3, 5, 7], [-2, 1, 4], [1, 0, 0]], "threads": 1},
 "timing": {"repetitions": 1}}
JSON
"$DRC" run "$dir/cfg.json" --quiet 2>/dev/null
for i in 0 1 2 3; do "$DRC" run "$dir/cfg.json" --shard "$i/4" --quiet 2>/dev/null; done
for i in 0 1 2 3; do [[ -s "$dir/out.shard-$i-of-4.json" ]] || { echo "no shard file $i"; exit 1; }; done
"$DRC" merge "$dir/merged.json" "$dir"/out.shard-{3,1,0,2}-of-4.json 2>/dev/null

# The same file up to timings: every key but the timing ones and the context's machine fields.
$PY - "$dir/out.json" "$dir/merged.json" <<'PYEOF'
import json, sys
TIMING = {"time", "first_frame_s", "prepare_s", "cast_s", "load_s", "time_s", "stages_s", "noise",
          "noisy", "context"}
def strip(v):
    if isinstance(v, dict):
        return {k: strip(x) for k, x in v.items() if k not in TIMING}
    if isinstance(v, list):
        return [strip(x) for x in v]
    return v
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for key in ("schema_version", "experiment", "config"):
    assert a[key] == b[key], f"{key} differs"
for key in ("git_commit", "git_dirty", "compiler", "flags", "build_type", "tbb_version"):
    for ctx in b["contexts"]:
        assert a["contexts"][0][key] == ctx[key], f"context.{key} differs"
assert "shard" not in b and len(b["merged_from"]) == 4
# every merged record names one of the pooled contexts, the one its shard measured it in
for rec in b["cases"]:
    assert 0 <= rec["context"] < len(b["contexts"]), rec["id"]
    assert b["contexts"][rec["context"]]["command_line"].endswith("--quiet")
assert [c["id"] for c in a["cases"]] == [c["id"] for c in b["cases"]], "case order differs"
assert len(a["cases"]) == 9
for x, y in zip(a["cases"], b["cases"]):
    assert strip(x) == strip(y), f"case {x['id']} differs"
shard = json.load(open(sys.argv[1].replace("out.json", "out.shard-1-of-4.json")))
assert shard["shard"]["index"] == 1 and shard["shard"]["count"] == 4
assert [c["id"] for c in shard["cases"]] == [c["id"] for c in a["cases"][1::4]]
print(f"merged == unsharded up to timings: {len(a['cases'])} cases from 4 shards")
PYEOF

refuse() {  # refuse EXPECTED_TEXT COMMAND...: exit non-zero, one 'drc: error:' line naming it
  local want=$1; shift
  set +e
  "$@" >"$dir/o" 2>"$dir/e"
  local rc=$?
  set -e
  [[ $rc -ne 0 ]] || { echo "accepted: $*"; exit 1; }
  [[ $(wc -l <"$dir/e") -eq 1 ]] && grep -q "^drc: error: .*$want" "$dir/e" || {
    echo "expected one 'drc: error: ...$want' line from: $*"; cat "$dir/e"; exit 1; }
}
rm -f "$dir"/out.shard-*-of-2.json "$dir"/out.shard-0-of-0.json
for bad in 3/2 0/0 x 1/ /2 -1/2 1/2/3 " 1/2" 99999999999999999999/2 2/2; do
  refuse "--shard" "$DRC" run "$dir/cfg.json" --shard "$bad" --quiet
done
ls "$dir" | grep -q -- "-of-2\|-of-0" && { echo "a refused --shard wrote a file"; exit 1; }

S=("$dir"/out.shard-{0,1,2,3}-of-4.json)
refuse "shard 3/4 is missing" "$DRC" merge "$dir/m2.json" "${S[0]}" "${S[1]}" "${S[2]}"
refuse "given twice" "$DRC" merge "$dir/m2.json" "${S[@]}" "${S[2]}"
refuse "not a shard file" "$DRC" merge "$dir/m2.json" "${S[@]}" "$dir/out.json"
$PY - "${S[2]}" "$dir/bad_schema.json" "$dir/bad_commit.json" "$dir/overlap.json" "$dir/partial.json" "$dir/other_cfg.json" "${S[1]}" <<'PYEOF'
import json, sys
src, schema, commit, overlap, partial, other, s1 = sys.argv[1:8]
d = json.load(open(src))
json.dump(dict(d, schema_version=99), open(schema, "w"))
json.dump(dict(d, contexts=[dict(c, git_commit="0" * 40) for c in d["contexts"]]), open(commit, "w"))
one = json.load(open(s1))  # shard 2 claiming a case of shard 1 as well
json.dump(dict(d, cases=d["cases"] + one["cases"][:1]), open(overlap, "w"))
json.dump(dict(d, cases=d["cases"][:-1]), open(partial, "w"))
cfg = json.loads(json.dumps(d["config"])); cfg["sweep"]["dims"] = 21
json.dump(dict(d, config=cfg), open(other, "w"))
PYEOF
refuse "schema_version 99" "$DRC" merge "$dir/m2.json" "${S[0]}" "${S[1]}" "$dir/bad_schema.json" "${S[3]}"
refuse "differ in context.git_commit" "$DRC" merge "$dir/m2.json" "${S[0]}" "${S[1]}" "$dir/bad_commit.json" "${S[3]}"
refuse "in both" "$DRC" merge "$dir/m2.json" "${S[0]}" "${S[1]}" "$dir/overlap.json" "${S[3]}"
refuse "cases are missing" "$DRC" merge "$dir/m2.json" "${S[0]}" "${S[1]}" "$dir/partial.json" "${S[3]}"
refuse "different configs" "$DRC" merge "$dir/m2.json" "${S[0]}" "${S[1]}" "$dir/other_cfg.json" "${S[3]}"
refuse "also an input" "$DRC" merge "${S[0]}" "${S[@]}"
[[ ! -e "$dir/m2.json" ]] || { echo "a refused merge wrote its output"; exit 1; }
echo "refusals: bad --shard values, missing/duplicate/unsharded/mismatched/overlapping/partial shards"
