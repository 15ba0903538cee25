"""Results files of ``drc run`` as one flat row per case.

``load(path)`` returns a list of dicts whose keys are the record's fields joined by dots
(``time.median_s``, ``rays.hit``, ``visits.total``, ...); lists of numbers (the timed samples)
stay lists. Each row also carries the file's ``experiment`` and the fields of the context it was
measured in, prefixed ``context.``. ``frame(path)`` gives the same rows as a pandas DataFrame when
pandas is installed.
"""
import json

__all__ = ["load", "frame"]


def _flatten(prefix, value, row):
    if isinstance(value, dict):
        for k, v in value.items():
            _flatten(f"{prefix}.{k}" if prefix else k, v, row)
    else:
        row[prefix] = value


def _context_of(doc, case):
    contexts = doc.get("contexts")
    ref = case.get("context_id", case.get("context"))
    if isinstance(contexts, list) and isinstance(ref, int) and 0 <= ref < len(contexts):
        return contexts[ref]
    if isinstance(contexts, dict) and isinstance(ref, str) and ref in contexts:
        return contexts[ref]
    ctx = doc.get("context")
    return ctx if isinstance(ctx, dict) else {}


def load(path):
    """One flat dict per case of the results file at ``path``."""
    with open(path, encoding="utf-8") as f:
        try:
            doc = json.load(f)
        except json.JSONDecodeError as e:
            raise ValueError(f"drc.results: {path} is not JSON: {e}") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("cases"), list):
        raise ValueError(f"drc.results: {path} is not a drc results file (no 'cases' list)")
    rows = []
    for case in doc["cases"]:
        if not isinstance(case, dict):
            raise ValueError(f"drc.results: {path}: a case is not an object")
        row = {"experiment": doc.get("experiment")}
        ctx = _context_of(doc, case)
        for key in ("git_commit", "git_dirty", "cpu", "host", "date", "build_type", "compiler"):
            if key in ctx:
                row[f"context.{key}"] = ctx[key]
        _flatten("", case, row)
        rows.append(row)
    return rows


def frame(path):
    """The rows of ``load(path)`` as a pandas DataFrame (needs pandas)."""
    try:
        import pandas
    except ImportError:
        raise ImportError("drc.results.frame needs pandas (apt-get install python3-pandas); "
                          "drc.results.load gives the same rows as dicts") from None
    return pandas.DataFrame(load(path))
