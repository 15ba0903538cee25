"""Reading drc results files in the Python tools: each record's own context, a
one-line description of the contexts a set of records was measured in, the footer every plot
carries (commit and machine), and the one rule for speedups the hardware cannot give.

Schema 2 files list their contexts under "contexts" and each record names one by index;
schema 1 files have a single "context" block claimed for every record.
"""
import json


def load(path):
    with open(path) as f:
        return json.load(f)


def contexts(doc):
    if "contexts" in doc:
        return doc["contexts"]
    return [doc["context"]] if "context" in doc else []


def context_of(doc, rec):
    cs = contexts(doc)
    if "contexts" not in doc:
        return cs[0] if cs else {}
    i = rec.get("context")
    return cs[i] if isinstance(i, int) and 0 <= i < len(cs) else {}


def describe(ctx):
    commit = ctx.get("git_commit", "unknown")[:10] + (" (dirty)" if ctx.get("git_dirty") else "")
    return (f"{ctx.get('cpu', '?')}, {ctx.get('cores', '?')} cores, host {ctx.get('host', '?')}, "
            f"commit {commit}, {ctx.get('build_type', '?')}, {ctx.get('date', '?')}")


def machine_line(doc, records=None):
    """The distinct contexts of the records (all of the file's by default), one line."""
    records = doc.get("cases", []) if records is None else records
    seen = []
    for rec in records:
        d = describe(context_of(doc, rec))
        if d not in seen:
            seen.append(d)
    if not seen:
        return "no context"
    if len(seen) == 1:
        return seen[0]
    return f"{len(seen)} contexts: " + "; ".join(seen)


def footer(fig, doc_or_docs, records=None):
    """Commit and machine at the bottom of a matplotlib figure."""
    docs = doc_or_docs if isinstance(doc_or_docs, list) else [doc_or_docs]
    lines = []
    for d in docs:
        line = machine_line(d, records if len(docs) == 1 else None)
        if line not in lines:
            lines.append(line)
    import textwrap
    text = textwrap.fill("measured: " + " | ".join(lines), 135)
    # Room under the axes for the footer's lines, so that it never covers the x label.
    n = text.count("\n") + 1
    fig.subplots_adjust(bottom=fig.subplotpars.bottom + 0.025 * n)
    fig.text(0.01, 0.005, text, fontsize=6, ha="left", va="bottom", color="#444444")


def impossible_speedup(speedup, threads):
    """A speedup above the number of threads used is no result: the hardware cannot give it (on
    these machines, a 1-thread case slowed by a co-tenant). Tools flag it and never plot it."""
    return speedup > threads
