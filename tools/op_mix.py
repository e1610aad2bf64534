#!/usr/bin/env python3
"""Instruction mix of a program run: which kinds of instructions it executes, and how many.

The simulator's run loop is bound by how many floating-point operations a control period
issues (an x86 core has two or three ports for them), not by its instruction count alone: an
integer test replaced by floating-point arithmetic made a crossing slower with fewer
instructions (docs/performance.md, session 8). This tool counts both. It runs the program under
callgrind with a per-instruction dump, disassembles the program with objdump, and sums the
executed instructions by mnemonic, and by class: floating-point arithmetic (scalar or packed:
add, sub, mul, fma, div, sqrt, min, max, compare), floating-point logic and moves, loads and
stores, integer work, branches.

    cargo build --release -p antisway-sim --example one_crossing
    python3 tools/op_mix.py target/release/examples/one_crossing "paper-tail 4 pid" "paper-tail 1 pid" 3

counts the run with the first arguments minus the run with the second, divided by the last
number: here, per crossing with the model's one-time work (its tables) taken out. Only
instructions of the program's own binary are counted (not libm's or libc's). Last, the source
lines (file:line, from the binary's debug information) whose floating-point arithmetic ran most,
or whose instructions of the class LINE_CLASS names (e.g. LINE_CLASS=load/store).
"""
import collections
import os
import re
import subprocess
import sys
import tempfile


def executed(cg_file, binary):
    """{(address, source file, line): executed count} for the instructions of `binary` in a
    callgrind dump made with --dump-instr=yes (positions: instr line)."""
    counts = collections.Counter()
    names = {"ob": {}, "fl": {}}
    ob = None
    fl = None
    skip_next = False
    addr = 0
    line_no = 0
    binary = os.path.realpath(binary)
    with open(cg_file) as f:
        for raw in f:
            raw = raw.rstrip("\n")
            # An object's or file's name comes with its first mention; later ones give the
            # number alone. ob= sets the object; fl=, fi=, fe= the source file.
            m = re.match(r"(c?ob|c?fl|fi|fe|cfi|cfl)=\((\d+)\)(?: (.*))?", raw)
            if m:
                kind = "ob" if m.group(1).endswith("ob") else "fl"
                if m.group(3):
                    names[kind][m.group(2)] = m.group(3)
                if m.group(1) == "ob":
                    ob = names["ob"].get(m.group(2))
                elif m.group(1) in ("fl", "fi", "fe"):
                    fl = names["fl"].get(m.group(2))
                continue
            if raw.startswith("calls="):
                skip_next = True
                continue
            if not raw or not (raw[0].isdigit() or raw[0] in "+-*"):
                continue
            parts = raw.split()
            for i, tok in enumerate(parts[:2]):
                base = addr if i == 0 else line_no
                if tok.startswith("0x"):
                    v = int(tok, 16)
                elif tok.startswith("+"):
                    v = base + int(tok[1:])
                elif tok.startswith("-"):
                    v = base - int(tok[1:])
                elif tok == "*":
                    v = base
                else:
                    v = int(tok)
                if i == 0:
                    addr = v
                else:
                    line_no = v
            if skip_next:
                skip_next = False
                continue
            if ob and os.path.realpath(ob) == binary and len(parts) >= 3:
                counts[(addr, fl, line_no)] += int(parts[2])
    return counts


def mnemonics(binary):
    """{address: mnemonic and operands} from objdump."""
    out = subprocess.run(
        ["objdump", "-d", "--no-show-raw-insn", binary],
        capture_output=True, text=True, check=True,
    ).stdout
    table = {}
    for line in out.splitlines():
        m = re.match(r"\s*([0-9a-f]+):\s+(\S+)\s*(.*)", line)
        if m:
            table[int(m.group(1), 16)] = (m.group(2), m.group(3))
    return table


FP_ARITH = re.compile(
    r"^v?(add|sub|mul|div|sqrt|min|max|cmp\w*|ucomi|comi|round|rcp|rsqrt|hadd|hsub|dp)(s|p)[sd]$"
    r"|^vfn?m(add|sub)\w*[sp][sd]$|^cvt\w+$|^vcvt\w+$"
)
FP_LOGIC = re.compile(r"^v?(and|andn|or|xor)p[sd]$|^v?p(and|andn|or|xor)q?$|^v?blendv?p[sd]$")


def classify(mnem, ops):
    if FP_ARITH.match(mnem):
        return "fp arithmetic"
    if FP_LOGIC.match(mnem):
        return "fp logic"
    mem = "(" in ops
    if mnem.startswith(("j", "call", "ret")):
        return "branch"
    if mnem.startswith(("vmov", "mov")):
        if mem:
            return "load/store"
        return "register move"
    if mem:
        return "other with memory operand"
    return "integer/other"


# The class whose source lines are listed last (environment variable LINE_CLASS, e.g.
# "load/store"; default floating-point arithmetic).
LINE_CLASS = os.environ.get("LINE_CLASS", "fp arithmetic")


def mix(binary, args):
    """({class: count}, {mnemonic: count}, {source line: count of LINE_CLASS}, count at
    unlisted addresses) of one run."""
    with tempfile.TemporaryDirectory() as d:
        cg = os.path.join(d, "cg.out")
        subprocess.run(
            ["valgrind", "--tool=callgrind", "--dump-instr=yes", f"--callgrind-out-file={cg}",
             binary] + args,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True,
        )
        counts = executed(cg, binary)
    table = mnemonics(binary)
    by_class = collections.Counter()
    by_mnem = collections.Counter()
    fp_lines = collections.Counter()
    unknown = 0
    for (a, fl, line_no), n in counts.items():
        if a not in table:
            unknown += n
            continue
        mnem, ops = table[a]
        c = classify(mnem, ops)
        by_class[c] += n
        by_mnem[mnem] += n
        if c == LINE_CLASS:
            short = "/".join((fl or "?").split("/")[-3:])
            fp_lines[f"{short}:{line_no}"] += n
    return by_class, by_mnem, fp_lines, unknown


def main():
    if len(sys.argv) != 5:
        sys.exit(__doc__)
    binary, long_args, short_args, div = sys.argv[1], sys.argv[2].split(), sys.argv[3].split(), float(sys.argv[4])
    c1, m1, l1, u1 = mix(binary, long_args)
    c0, m0, l0, u0 = mix(binary, short_args)
    by_class = {c: c1[c] - c0[c] for c in c1}
    by_mnem = {m: m1[m] - m0[m] for m in m1}
    fp_lines = {k: l1[k] - l0[k] for k in l1}
    total = sum(by_class.values())
    print(f"{binary} ({' '.join(long_args)}) − ({' '.join(short_args)}), / {div:g}: "
          f"{total / div / 1e6:.2f} M instructions"
          + (f" (and {(u1 - u0) / div / 1e6:.2f} M at addresses objdump did not list)" if u1 != u0 else ""))
    for c, n in sorted(by_class.items(), key=lambda kv: -kv[1]):
        print(f"  {c:<28} {n / div / 1e6:8.2f} M  {100 * n / total:5.1f} %")
    print("  most executed mnemonics:")
    for m, n in sorted(by_mnem.items(), key=lambda kv: -kv[1])[:20]:
        print(f"    {m:<14} {n / div / 1e6:8.2f} M")
    print(f"  source lines with the most {LINE_CLASS} (inlined code at its own line):")
    for k, n in sorted(fp_lines.items(), key=lambda kv: -kv[1])[:25]:
        print(f"    {k:<48} {n / div / 1e6:8.3f} M")


if __name__ == "__main__":
    main()
