#!/usr/bin/python3
"""The software prefetches that the timed casts depend on are in the object code.

GCC once compiled fr_bits' prefetch of the next slices' arrays to nothing, silently: it took the
prefetch function for one without side effects and deleted the calls (harness/core/prefetch.hpp).
No output and no count changes when that happens, only the time, so this test reads the
disassembly of the drc binary instead:
  - every timed fr_bits cast (cast_tile<..., Verify = false, ...>) calls prefetch_slice or holds
    its loops itself;
  - prefetch_slice, where it is a function of its own, holds three prefetch loops (row index,
    pieces, kept words);
  - some of fr_slice's sweeps (sweep_band) hold its prefetch of the next slice's runs.
Usage: prefetch_codegen.py OBJDUMP DRC_BINARY (x86-64: the loops are prefetcht0 instructions).
"""
import re
import subprocess
import sys


def functions(objdump, binary):
    """Demangled function name -> its instruction lines."""
    out = subprocess.run([objdump, "-d", "--no-show-raw-insn", "-C", binary], check=True,
                         capture_output=True, text=True).stdout
    funcs, name = {}, None
    header = re.compile(r"^[0-9a-f]+ <(.*)>:$")
    for line in out.splitlines():
        m = header.match(line)
        if m:
            name = m.group(1)
            funcs.setdefault(name, [])
        elif name is not None and line.strip():
            funcs[name].append(line)
    return funcs


def line_loops(lines):
    """Prefetches of a plain register stepped by a cache line: `prefetcht0 (%r)` then, within a
    few instructions, `add $0x40,%r`."""
    n = 0
    for i, line in enumerate(lines):
        m = re.search(r"prefetcht0\s+\((%\w+)\)$", line)
        if m and any(re.search(r"add\s+\$0x40," + re.escape(m.group(1)) + r"$", later)
                     for later in lines[i + 1:i + 6]):
            n += 1
    return n


def cast_args(name):
    """Template arguments of a cast_tile<T, Early, Verify, Simd> name."""
    m = re.search(r"cast_tile<([^<>]*)>\(", name)
    return [a.strip() for a in m.group(1).split(",")] if m else None


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: prefetch_codegen.py OBJDUMP DRC_BINARY")
    funcs = functions(sys.argv[1], sys.argv[2])
    failures = []
    slice_fn = [n for n in funcs if re.search(r"::prefetch_slice\(", n)]
    for n in slice_fn:
        if line_loops(funcs[n]) < 3:
            failures.append(f"{n}: {line_loops(funcs[n])} prefetch loops, 3 expected")
    # fr_bits' cast_tile<T, Early, Verify, Simd>(Cast<T> const&, ...); other kernels' differ.
    timed = [n for n in funcs if "::cast_tile<" in n and "Cast<" in n
             and "[clone .cold]" not in n and (a := cast_args(n)) and len(a) == 4 and a[2] == "false"]
    if not timed:
        failures.append("no timed fr_bits cast_tile in the binary (renamed? then update this test)")
    for n in timed:
        calls = any("call" in l and "prefetch_slice(" in l for l in funcs[n])
        if not calls and line_loops(funcs[n]) < 3:
            failures.append(f"{n}: neither calls prefetch_slice nor holds its loops")
    sweeps = [n for n in funcs if "::sweep_band<" in n
              and any("prefetcht0" in l for l in funcs[n])]
    if not sweeps:
        failures.append("no fr_slice sweep_band holds a prefetch")
    for f in failures:
        print("prefetch_codegen: " + f, file=sys.stderr)
    print(f"prefetch_codegen: {len(timed)} timed fr_bits casts, {len(slice_fn)} prefetch_slice, "
          f"{len(sweeps)} fr_slice sweeps with the prefetch: "
          + ("FAILED" if failures else "ok"))
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
