#!/usr/bin/env bash
# drc run under SIGINT: the results file stays valid JSON, the exit code says interrupted (130),
# and a rerun resumes, running only the missing cases. Usage: run_interrupt.sh DRC_BINARY
set -euo pipefail
DRC=$1
PY=/usr/bin/python3
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cat > "$dir/cfg.json" <<JSON
{"experiment": "interrupt", "output": "$dir/out.json",
 "setup": {"scenes": ["c60"]},
 "sweep": {"kernels": ["fr_ray"], "dims": 48, "views": "paper12", "threads": 1,
           "grain": [1, 2, 4, 8, 16, 32]},
 "timing": {"repetitions": 40}}
JSON
"$DRC" run "$dir/cfg.json" 2>"$dir/log" &
pid=$!
# Wait until at least one case is written, then interrupt.
for _ in $(seq 1 200); do
  [[ -s "$dir/out.json" ]] && break
  sleep 0.05
done
kill -INT "$pid"
set +e
wait "$pid"
rc=$?
set -e
[[ $rc -eq 130 ]] || { echo "expected exit 130 after SIGINT, got $rc"; cat "$dir/log"; exit 1; }
n1=$($PY -c "import json,sys; print(len(json.load(open(sys.argv[1]))['cases']))" "$dir/out.json")
echo "after SIGINT: $n1 of 72 cases in a valid file"
[[ $n1 -ge 1 && $n1 -lt 72 ]] || { echo "expected a partial file"; exit 1; }
"$DRC" run "$dir/cfg.json" --quiet 2>"$dir/log2"
grep -q "$n1 reused from" "$dir/log2" || { echo "rerun did not resume:"; cat "$dir/log2"; exit 1; }
n2=$($PY -c "import json,sys; print(len(json.load(open(sys.argv[1]))['cases']))" "$dir/out.json")
[[ $n2 -eq 72 ]] || { echo "expected 72 cases after resume, got $n2"; exit 1; }
echo "resumed: 72 cases"
