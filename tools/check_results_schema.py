#!/usr/bin/python3
"""Checks drc results files against results/schema/results.schema.json (Debian's
python3-jsonschema), and what a schema cannot say: every record of a schema 2 file names a context
that exists.

Usage: tools/check_results_schema.py [--schema SCHEMA] FILE...
Files that are not drc run results (no schema_version: Google Benchmark output, the machine
file) are listed as skipped. Exit 1 on the first invalid file, naming it and the JSON path.
"""
import json
import os
import sys

import jsonschema


def main():
    args = sys.argv[1:]
    schema_path = os.path.join(os.path.dirname(__file__), "..", "results", "schema",
                               "results.schema.json")
    if len(args) >= 2 and args[0] == "--schema":
        schema_path, args = args[1], args[2:]
    if not args:
        sys.exit(__doc__)
    with open(schema_path) as f:
        schema = json.load(f)
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    checked = 0
    for path in args:
        with open(path) as f:
            doc = json.load(f)
        if not isinstance(doc, dict) or "schema_version" not in doc:
            print(f"skipped (not a drc run results file): {path}")
            continue
        errors = sorted(validator.iter_errors(doc), key=lambda e: list(e.absolute_path))
        if errors:
            e = errors[0]
            where = "/" + "/".join(str(p) for p in e.absolute_path)
            sys.exit(f"{path}: invalid at {where}: {e.message[:300]} ({len(errors)} errors)")
        if doc["schema_version"] >= 2:
            n = len(doc["contexts"])
            for rec in doc["cases"]:
                if not 0 <= rec["context"] < n:
                    sys.exit(f"{path}: case {rec['id']} names context {rec['context']} of {n}")
        checked += 1
        print(f"valid: {path} (schema {doc['schema_version']}, {len(doc['cases'])} cases)")
    print(f"{checked} results files valid against {os.path.normpath(schema_path)}")


if __name__ == "__main__":
    main()
