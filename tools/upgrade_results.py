#!/usr/bin/python3
"""Rewrites a schema 1 drc results file as schema 2 without changing a measurement: the one
context block that the file claimed for every record becomes its single context, each record
names it (context 0), and the file says it was upgraded. Records keep what they had (no noise
block, no resolved case: a schema 1 run did not record them, so drc run never reuses them).

Usage: tools/upgrade_results.py IN.json OUT.json
"""
import json
import os
import sys


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    src, out = sys.argv[1:]
    with open(src) as f:
        doc = json.load(f)
    if doc.get("schema_version") != 1 or "context" not in doc:
        sys.exit(f"{src}: not a schema 1 results file")
    ctx = doc.pop("context")
    up = {"schema_version": 2, "experiment": doc["experiment"], "config": doc["config"],
          "contexts": [ctx],
          "upgraded": {"from_schema_version": 1, "by": "tools/upgrade_results.py",
                       "note": "one context for every record, as the schema 1 file claimed"},
          "cases": []}
    for rec in doc["cases"]:
        up["cases"].append(dict(rec, context=0))
    tmp = out + ".tmp"
    with open(tmp, "w") as f:
        json.dump(up, f, indent=1)
        f.write("\n")
    os.replace(tmp, out)
    print(f"wrote {out}: {len(up['cases'])} records, 1 context ({ctx.get('cpu')}, "
          f"commit {ctx.get('git_commit', '')[:10]})")


if __name__ == "__main__":
    main()
