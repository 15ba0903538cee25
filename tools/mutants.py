#!/usr/bin/python3
"""Mutation testing of drc: does the test suite catch small planted bugs?

Each mutant in tools/mutants.json is one small textual change located by content (a file, an exact
snippet that must occur exactly once, its replacement), so it survives refactors that move code;
a snippet that is gone or ambiguous is reported as "not found" / "ambiguous", a failure, so the
list is kept current. The tool copies the working tree (tracked and untracked, not ignored files)
into a scratch tree (default build-mutants/src, its build dir build-mutants/src/build reused
across mutants and runs, so rebuilds are incremental; ccache when installed), builds and runs the
tests of every selected mutant once unmutated (the baseline: they must pass), then for each
mutant: applies it, rebuilds drc and drc_tests, runs the tests it names (a gtest filter and/or a
ctest regex), records which test caught it, and reverts it. The working tree is never touched.

Prints a table (mutant, room, result, caught by, time) and the survival rate; exits 1 when a
mutant survives or cannot be applied or built, 0 when every mutant not marked equivalent died.
Mutants marked "equivalent" (no observable change, with the reason) are listed, not run, unless
--run-equivalent.

  /usr/bin/python3 tools/mutants.py                      # the whole list
  /usr/bin/python3 tools/mutants.py --subset fast        # the CI subset (tools/run_tests.sh)
  /usr/bin/python3 tools/mutants.py --only fr_carry_off_by_one,xray_float_sum
  /usr/bin/python3 tools/mutants.py --list
  /usr/bin/python3 tools/mutants.py --out results/mutants.md   # also write the report
"""

import argparse
import datetime
import json
import os
import platform
import re
import shutil
import socket
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LIST = os.path.join(ROOT, "tools", "mutants.json")


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def run(cmd, cwd=None, timeout=None, env=None):
    """Runs cmd; returns (returncode or None on timeout, combined output, seconds)."""
    t0 = time.monotonic()
    try:
        p = subprocess.run(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           timeout=timeout, text=True, errors="replace")
        return p.returncode, p.stdout, time.monotonic() - t0
    except subprocess.TimeoutExpired as e:
        out = e.stdout.decode(errors="replace") if isinstance(e.stdout, bytes) else (e.stdout or "")
        return None, out, time.monotonic() - t0


def load_mutants(path):
    with open(path) as f:
        doc = json.load(f)
    mutants = doc["mutants"]
    names = set()
    for m in mutants:
        for key in ("name", "room", "file", "find", "replace", "why"):
            if key not in m:
                sys.exit(f"mutants: {path}: mutant {m.get('name', '?')} has no '{key}'")
        if not (m.get("gtest") or m.get("ctest")):
            sys.exit(f"mutants: {path}: mutant {m['name']} names no tests (gtest or ctest)")
        if m["name"] in names:
            sys.exit(f"mutants: {path}: mutant {m['name']} listed twice")
        if m["find"] == m["replace"]:
            sys.exit(f"mutants: {path}: mutant {m['name']} changes nothing")
        names.add(m["name"])
    return mutants


# ---- the scratch tree ---------------------------------------------------------------------------

def source_files(repo):
    out = subprocess.run(["git", "-C", repo, "ls-files", "-z", "--cached", "--others",
                          "--exclude-standard"], stdout=subprocess.PIPE, check=True).stdout
    return sorted({p for p in out.decode().split("\0") if p and os.path.isfile(os.path.join(repo, p))})


def same_content(a, b):
    if not os.path.isfile(b) or os.path.getsize(a) != os.path.getsize(b):
        return False
    with open(a, "rb") as fa, open(b, "rb") as fb:
        return fa.read() == fb.read()


def sync_tree(repo, scratch, build_name):
    """Makes scratch a copy of the working tree. Files whose content changed are rewritten (so
    their mtime is now and make rebuilds what depends on them); unchanged files are left alone."""
    files = source_files(repo)
    os.makedirs(scratch, exist_ok=True)
    changed = 0
    for rel in files:
        src, dst = os.path.join(repo, rel), os.path.join(scratch, rel)
        if same_content(src, dst):
            continue
        os.makedirs(os.path.dirname(dst), exist_ok=True)
        shutil.copyfile(src, dst)
        shutil.copymode(src, dst)
        changed += 1
    keep = set(files)
    for dirpath, dirnames, filenames in os.walk(scratch):
        rel_dir = os.path.relpath(dirpath, scratch)
        if rel_dir == ".":
            dirnames[:] = [d for d in dirnames if d != build_name]
        for fn in filenames:
            rel = os.path.normpath(os.path.join(rel_dir, fn))
            if rel not in keep:
                os.remove(os.path.join(dirpath, fn))
                changed += 1
    return changed


def configure(scratch, build, mpi, jobs):
    if os.path.exists(os.path.join(build, "CMakeCache.txt")):
        return
    # The flags of tools/run_tests.sh's Release build, so that ccache serves the scratch build
    # from that build's objects (same flags, paths relative to CCACHE_BASEDIR).
    cmd = ["cmake", "-S", scratch, "-B", build, "-DCMAKE_BUILD_TYPE=Release", "-DDRC_WERROR=ON",
           "-DDRC_BUILD_BENCH=OFF", f"-DDRC_MPI={'ON' if mpi else 'OFF'}"]
    if shutil.which("ccache"):
        cmd.append("-DCMAKE_CXX_COMPILER_LAUNCHER=ccache")
    rc, out, _ = run(cmd)
    if rc != 0:
        sys.exit(f"mutants: configuring the scratch build failed:\n{out[-3000:]}")


def build(build_dir, jobs):
    return run(["cmake", "--build", build_dir, "-j", str(jobs), "--target", "drc", "drc_tests"])


def room_target(path):
    """The static library a .cpp of the harness or kernels/ compiles into, or None (a header, the
    CLI, a test, anything else: those get the full build)."""
    parts = path.split("/")
    if not path.endswith(".cpp"):
        return None
    if parts[0] == "harness" and len(parts) == 3:
        return "drc_" + parts[1]
    if parts[0] == "kernels" and len(parts) == 2:
        return "drc_kernels"
    return None


class Builder:
    """Rebuilds as little as each mutant needs. A mutant in one room's .cpp whose tests are gtest
    only rebuilds that room's library and relinks drc_tests (CMake's TARGET/fast rules, which skip
    the dependency walk); the rooms of reverted mutants are rebuilt with it, so no library keeps a
    mutated object. Anything else (a header, tests that run the drc binary) gets the full build."""

    def __init__(self, build_dir, jobs):
        self.build_dir, self.jobs = build_dir, jobs
        self.stale_rooms, self.stale_all = set(), False

    def _run(self, target):
        return run(["cmake", "--build", self.build_dir, "-j", str(self.jobs), "--target", target])

    @staticmethod
    def needs_full(m):
        return room_target(m["file"]) is None or bool(m.get("ctest"))

    def build_for(self, m):
        room = room_target(m["file"])
        if self.needs_full(m) or self.stale_all:
            rc, out, secs = build(self.build_dir, self.jobs)
            if rc == 0:
                self.stale_rooms.clear()
                self.stale_all = False
            return rc, out, secs
        total, log_out = 0.0, ""
        for target in sorted(self.stale_rooms | {room}) + ["drc_tests"]:
            rc, out, secs = self._run(target + "/fast")
            total += secs
            log_out += out
            if rc != 0:
                return rc, log_out, total
        self.stale_rooms.clear()
        return 0, log_out, total

    def reverted(self, m):
        room = room_target(m["file"])
        if room is None:
            self.stale_all = True
        else:
            self.stale_rooms.add(room)


# ---- running tests ------------------------------------------------------------------------------

def run_tests(m, build_dir, timeout):
    """Runs the mutant's tests; returns (passed, caught_by, seconds, ran_count, output)."""
    total_s, ran, output = 0.0, 0, ""
    if m.get("gtest"):
        exe = os.path.join(build_dir, "tests", "drc_tests")
        rc, out, s = run([exe, f"--gtest_filter={m['gtest']}", "--gtest_brief=1"], cwd=build_dir,
                         timeout=timeout)
        total_s += s
        output += out
        counted = re.search(r"\[==========\] (\d+) tests? from", out)
        ran += int(counted.group(1)) if counted else 0
        if rc is None:
            return False, "timeout (gtest)", total_s, ran, output
        if rc != 0:
            failed = re.findall(r"^\[  FAILED  \] ([\w/.]+)", out, re.M)
            return False, ", ".join(dict.fromkeys(failed)) or f"gtest exit {rc}", total_s, ran, output
    if m.get("ctest"):
        rc, out, s = run(["ctest", "--test-dir", build_dir, "-R", m["ctest"], "--output-on-failure",
                          "--timeout", str(int(timeout))], timeout=timeout + 60)
        total_s += s
        output += out
        counted = re.search(r"tests passed, \d+ tests failed out of (\d+)", out)
        ran += int(counted.group(1)) if counted else 0
        if rc is None:
            return False, "timeout (ctest)", total_s, ran, output
        if rc != 0:
            failed = re.findall(r"^\s*\d+ - (\S+) \(", out, re.M)
            return False, ", ".join(dict.fromkeys(failed)) or f"ctest exit {rc}", total_s, ran, output
    return True, "", total_s, ran, output


def selection(m):
    return (m.get("gtest", ""), m.get("ctest", ""))


# ---- the report ---------------------------------------------------------------------------------

def git(*args):
    return subprocess.run(["git", "-C", ROOT, *args], stdout=subprocess.PIPE,
                          stderr=subprocess.DEVNULL, text=True).stdout.strip()


def machine():
    cpu = "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{socket.gethostname()}, {cpu}, {os.cpu_count()} cores, {platform.system()} {platform.release()}"


def load_avg():
    try:
        return " ".join(f"{x:.1f}" for x in os.getloadavg())
    except OSError:
        return "?"


def tree_state():
    """The commit the scratch tree was copied from, and whether the working tree differed."""
    dirty = "dirty" if git("status", "--porcelain", "--untracked-files=no") else "clean"
    return f"{git('rev-parse', 'HEAD')} ({dirty} tree)"


def report(rows, args, started, elapsed, load_start, load_end, state):
    run_rows = [r for r in rows if r["result"] not in ("equivalent",)]
    killed = sum(1 for r in run_rows if r["result"] == "killed")
    survived = [r for r in run_rows if r["result"] == "survived"]
    errors = [r for r in run_rows if r["result"] not in ("killed", "survived")]
    equivalent = [r for r in rows if r["result"] == "equivalent"]
    lines = [
        "# Mutation testing: planted bugs and the tests that catch them",
        "",
        f"Command: `/usr/bin/python3 tools/mutants.py {' '.join(args)}`".rstrip() + "  ",
        f"Commit: {state}  ",
        f"Date: {started.strftime('%Y-%m-%d %H:%M UTC')}, {elapsed / 60:.1f} min in all  ",
        f"Machine: {machine()}; load average {load_start} at the start, {load_end} at the end",
        "",
        f"**{killed} of {len(run_rows)} mutants killed, {len(survived)} survived "
        f"(survival rate {100.0 * len(survived) / max(1, len(run_rows)):.1f}%), "
        f"{len(errors)} not applied or not built, {len(equivalent)} marked equivalent (not run).**",
        "",
        "Each mutant is one small textual change (tools/mutants.json: file, exact snippet, "
        "replacement); build and test times are for this machine and its load.",
        "",
        "| mutant | room | file | result | caught by | build s | test s |",
        "|---|---|---|---|---|---:|---:|",
    ]
    for r in rows:
        caught = r["caught_by"].replace("|", "\\|")
        if len(caught) > 90:
            caught = caught[:87] + "..."
        lines.append(f"| {r['name']} | {r['room']} | {r['file']} | {r['result']} | {caught} | "
                     f"{r['build_s']:.0f} | {r['test_s']:.1f} |")
    if equivalent:
        lines += ["", "Equivalent mutants (no observable change; kept in the list, not run):", ""]
        for r in equivalent:
            lines.append(f"- {r['name']}: {r['caught_by']}")
    return "\n".join(lines) + "\n", bool(survived or errors)


# ---- main ---------------------------------------------------------------------------------------

def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog=__doc__.split("\n\n", 1)[1])
    ap.add_argument("--subset", choices=["all", "fast"], default="all",
                    help="fast: the CI subset (mutants marked fast), all: the whole list")
    ap.add_argument("--only", default="", help="comma-separated mutant names")
    ap.add_argument("--list", action="store_true", help="print the mutants and exit")
    ap.add_argument("--scratch", default=os.path.join(ROOT, "build-mutants"),
                    help="scratch directory (default build-mutants/, ignored by git)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--timeout", type=float, default=0,
                    help="seconds per mutant's tests (default: 5x the baseline + 60)")
    ap.add_argument("--run-equivalent", action="store_true",
                    help="also run the mutants marked equivalent")
    ap.add_argument("--no-mpi", action="store_true", help="configure the scratch build without MPI")
    ap.add_argument("--out", default="", help="also write the report (markdown) to this file")
    ap.add_argument("--mutants", default=LIST, help=argparse.SUPPRESS)
    args = ap.parse_args()

    # ccache rewrites absolute paths under its base dir to relative ones: the scratch tree (inside
    # the repository) then hashes like the repository itself.
    os.environ.setdefault("CCACHE_BASEDIR", ROOT)
    mutants = load_mutants(args.mutants)
    if args.subset == "fast":
        mutants = [m for m in mutants if m.get("fast")]
    if args.only:
        wanted = [n.strip() for n in args.only.split(",") if n.strip()]
        unknown = [n for n in wanted if n not in {m["name"] for m in mutants}]
        if unknown:
            sys.exit(f"mutants: unknown mutant(s): {', '.join(unknown)}")
        mutants = [m for m in mutants if m["name"] in wanted]
    if args.list:
        for m in mutants:
            tag = " [fast]" if m.get("fast") else ""
            eq = f" [equivalent: {m['equivalent']}]" if m.get("equivalent") else ""
            print(f"{m['name']:<36} {m['room']:<11} {m['file']}{tag}{eq}\n    {m['why']}")
        return 0

    started = datetime.datetime.now(datetime.timezone.utc)
    t_start = time.monotonic()
    load_start = load_avg()
    scratch = os.path.abspath(args.scratch)
    src = os.path.join(scratch, "src")
    build_dir = os.path.join(src, "build")
    mpi = not args.no_mpi and shutil.which("mpicxx") is not None
    if not mpi and any(m.get("needs_mpi") for m in mutants):
        log("mutants: no MPI (mpicxx) here: the MPI mutants will be reported as not built")

    state = tree_state()
    changed = sync_tree(ROOT, src, "build")
    log(f"mutants: scratch tree {src} ({changed} files updated), build {build_dir}")
    configure(src, build_dir, mpi, args.jobs)

    # Every mutant's snippet must be found exactly once before anything is built.
    rows, todo = [], []
    for m in mutants:
        row = {"name": m["name"], "room": m["room"], "file": m["file"], "result": "",
               "caught_by": "", "build_s": 0.0, "test_s": 0.0}
        rows.append(row)
        if m.get("equivalent") and not args.run_equivalent:
            row["result"], row["caught_by"] = "equivalent", m["equivalent"]
            continue
        path = os.path.join(src, m["file"])
        if not os.path.isfile(path):
            row["result"], row["caught_by"] = "not found", f"no file {m['file']}"
            continue
        with open(path) as f:
            n = f.read().count(m["find"])
        if n != 1:
            row["result"] = "not found" if n == 0 else "ambiguous"
            row["caught_by"] = f"snippet occurs {n} times in {m['file']}"
            continue
        if m.get("needs_mpi") and not mpi:
            row["result"], row["caught_by"] = "not built", "needs an MPI build"
            continue
        todo.append((m, row))
    for r in rows:
        if r["result"] in ("not found", "ambiguous"):
            log(f"mutants: {r['name']}: {r['result']}: {r['caught_by']}")

    # Baseline: the unmutated tree builds and every selected mutant's tests pass.
    log("mutants: baseline build")
    rc, out, build_s = build(build_dir, args.jobs)
    if rc != 0:
        sys.exit(f"mutants: the unmutated scratch tree does not build:\n{out[-4000:]}")
    baseline = {}
    exe = os.path.join(build_dir, "tests", "drc_tests")
    for m, _ in todo:
        key = selection(m)
        if key in baseline:
            continue
        # Each pattern of the filter must match a test (a renamed suite must not go unnoticed).
        for pattern in filter(None, m.get("gtest", "").split(":")):
            rc, out, _ = run([exe, "--gtest_list_tests", f"--gtest_filter={pattern}"])
            if rc != 0 or not re.search(r"^  \S", out, re.M):
                sys.exit(f"mutants: {m['name']}: gtest pattern '{pattern}' matches no test")
        ok, caught, secs, ran, out = run_tests(m, build_dir, timeout=1800)
        if not ok or ran == 0:
            why = caught if not ok else "the selection runs no test"
            sys.exit(f"mutants: baseline: tests of {m['name']} ({key}) fail unmutated: {why}\n"
                     f"{out[-3000:]}")
        baseline[key] = secs
        log(f"mutants: baseline {key}: {ran} tests pass in {secs:.1f} s")

    builder = Builder(build_dir, args.jobs)
    # The room-only mutants first: until the first full build the drc binary (which some gtest
    # tests run) is the unmutated baseline's; each full build after that holds only its mutant.
    todo.sort(key=lambda mr: Builder.needs_full(mr[0]))
    for i, (m, row) in enumerate(todo):
        path = os.path.join(src, m["file"])
        with open(path) as f:
            original = f.read()
        timeout = args.timeout or 5 * baseline[selection(m)] + 60
        try:
            with open(path, "w") as f:
                f.write(original.replace(m["find"], m["replace"], 1))
            rc, out, row["build_s"] = builder.build_for(m)
            if rc != 0:
                row["result"], row["caught_by"] = "build failed", (
                    re.findall(r"error: .*", out) or ["(see the build log)"])[0]
            else:
                ok, caught, row["test_s"], _, _ = run_tests(m, build_dir, timeout)
                row["result"] = "survived" if ok else "killed"
                row["caught_by"] = caught
        finally:
            with open(path, "w") as f:  # reverted; its mtime is now, so the next build rebuilds it
                f.write(original)
            builder.reverted(m)
        log(f"mutants: [{i + 1}/{len(todo)}] {m['name']}: {row['result']}"
            f"{' by ' + row['caught_by'] if row['caught_by'] else ''} "
            f"(build {row['build_s']:.0f} s, tests {row['test_s']:.1f} s)")

    text, failed = report(rows, sys.argv[1:], started, time.monotonic() - t_start, load_start,
                          load_avg(), state)
    print(text)
    if args.out:
        tmp = args.out + ".tmp"
        with open(tmp, "w") as f:
            f.write(text)
        os.replace(tmp, args.out)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
