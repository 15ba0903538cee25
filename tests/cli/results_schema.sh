#!/usr/bin/env bash
# The results files against their JSON Schema (results/schema/results.schema.json):
# every committed results file, a freshly produced one, a merged one, and a broken one that must
# be refused. Usage: results_schema.sh DRC_BINARY
set -euo pipefail
DRC=$1
PY=/usr/bin/python3
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
CHECK="$PY $ROOT/tools/check_results_schema.py"
$PY -c "import jsonschema" 2>/dev/null || { echo "python3-jsonschema missing (setup.sh installs it)"; exit 1; }
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cat > "$dir/cfg.json" <<JSON
{"experiment": "schema", "output": "$dir/out.json",
 "setup": {"scenes": ["c60"]},
 "sweep": {"kernels": ["fr_ray", "dda"], "dims": 16, "views": [[3, 5, 7], [1, 0, 0]], "threads": 1},
 "timing": {"repetitions": 2, "max_repetitions": 4}}
JSON
"$DRC" run "$dir/cfg.json" --quiet 2>/dev/null
for i in 0 1; do "$DRC" run "$dir/cfg.json" --shard "$i/2" --quiet 2>/dev/null; done
"$DRC" merge "$dir/merged.json" "$dir"/out.shard-{0,1}-of-2.json 2>/dev/null
$CHECK "$ROOT"/results/*.json "$dir/out.json" "$dir/merged.json"
# The check can fail: a record without its context, a negative time, a context index out of range.
$PY - "$dir/out.json" "$dir" <<'PYEOF'
import json, sys
d = json.load(open(sys.argv[1]))
a = json.loads(json.dumps(d)); del a["cases"][0]["context"]
b = json.loads(json.dumps(d)); b["cases"][0]["time"]["all_s"][0] = -1
c = json.loads(json.dumps(d)); c["cases"][0]["context"] = 7
for name, doc in (("no_context", a), ("negative", b), ("bad_index", c)):
    json.dump(doc, open(f"{sys.argv[2]}/{name}.json", "w"))
PYEOF
for bad in no_context negative bad_index; do
  if $CHECK "$dir/$bad.json" >/dev/null 2>&1; then echo "schema check accepted $bad.json"; exit 1; fi
done
# drc hardcases writes JSON with its context; the markdown derived from it (--from) is the same.
"$DRC" hardcases --config "$ROOT/configs/hard_cases.json" --case axes_both_signs --kernel fr_ray \
  --out "$dir/hc.json" --markdown "$dir/hc.md" --quiet
"$DRC" hardcases --from "$dir/hc.json" --markdown "$dir/hc2.md"
cmp -s "$dir/hc.md" "$dir/hc2.md" || { echo "hardcases --from gave other markdown"; exit 1; }
$PY -c "import json,sys; d=json.load(open(sys.argv[1])); assert d['kind'] == 'drc hardcases' and len(d['context']['git_commit']) == 40 and d['results'][0]['ok']" "$dir/hc.json"
grep -q "^Measured at commit " "$dir/hc.md" || { echo "hardcases markdown names no commit"; exit 1; }
echo "schema check: committed, fresh and merged results valid; 3 broken files refused; hardcases JSON -> markdown"
