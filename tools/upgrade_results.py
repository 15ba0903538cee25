#!/usr/bin/python3
"""Rewrites an older drc results file in the current schema (3) without changing a measurement.

Schema 1 -> 2: the one context block that the file claimed for every record becomes its single
context, each record names it (context 0). Records keep what they had (no noise block, no
resolved case: a schema 1 run did not record them, so drc run never reuses them).
Schema 2 -> 3: the counters' one-meaning names: visits.total -> visits.tested, visits.skipped ->
visits.proven_empty, visits.decided = their sum; the verdicts named by the set they cover
(exactly_once -> tested_exactly_once, or decided_exactly_once where voxels were proven empty;
front_set_exact likewise; skipped_checked -> proven_empty_checked).
The file says what was upgraded ("upgraded": the first schema and a note per step).

Usage: tools/upgrade_results.py IN.json OUT.json
"""
import json
import os
import sys


def one_to_two(doc):
    ctx = doc.pop("context")
    up = {"schema_version": 2, "experiment": doc["experiment"], "config": doc["config"],
          "contexts": [ctx],
          "upgraded": {"from_schema_version": 1, "by": "tools/upgrade_results.py",
                       "note": "one context for every record, as the schema 1 file claimed"},
          "cases": []}
    for rec in doc["cases"]:
        up["cases"].append(dict(rec, context=0))
    return up


def two_to_three(doc):
    for rec in doc["cases"]:
        v = rec.get("visits")
        if not isinstance(v, dict):
            continue
        tested, empty = v.pop("total", 0), v.pop("skipped", 0)
        out = {"tested": tested, "proven_empty": empty, "decided": tested + empty}
        covered = "decided" if empty > 0 else "tested"
        for key, value in v.items():
            if key in ("exactly_once", "front_set_exact"):
                out[f"{covered}_{key}"] = value
            elif key == "skipped_checked":
                out["proven_empty_checked"] = value
            else:
                out[key] = value
        rec["visits"] = out
    note = "counters and verdicts renamed to their one-meaning names (schema 2 -> 3)"
    up = doc.get("upgraded") or {"from_schema_version": 2, "by": "tools/upgrade_results.py"}
    up["note"] = f"{up['note']}; {note}" if up.get("note") else note
    doc["upgraded"] = up
    doc["schema_version"] = 3
    return doc


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    src, out = sys.argv[1:]
    with open(src) as f:
        doc = json.load(f)
    version = doc.get("schema_version")
    if version == 1 and "context" in doc:
        doc = one_to_two(doc)
        version = 2
    if version != 2:
        sys.exit(f"{src}: not a schema 1 or 2 results file")
    doc = two_to_three(doc)
    tmp = out + ".tmp"
    with open(tmp, "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")
    os.replace(tmp, out)
    ctx = doc["contexts"][0] if doc["contexts"] else {}
    print(f"wrote {out}: {len(doc['cases'])} records, {len(doc['contexts'])} context(s) "
          f"({ctx.get('cpu')}, commit {str(ctx.get('git_commit', ''))[:10]})")


if __name__ == "__main__":
    main()
