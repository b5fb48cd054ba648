#!/usr/bin/env python3
"""Where a workload's instructions go, by line of the project's own code.

callgrind's own annotation credits an inlined instruction to its innermost frame, which in
this code is mostly core's slice and iterator code (`index.rs`, `macros.rs`,
`uint_macros.rs`): the loop control and range checks of every loop look alike there. This
script credits each instruction to the innermost frame that is a file of this repository
(`addr2line -i` on the binary's line tables), so a loop's control lands on the loop's line.

    valgrind --tool=callgrind --dump-instr=yes --callgrind-out-file=/tmp/cg \\
        target/release/fcmsim bench --robots 40 --seconds 600
    benches/attribute.py /tmp/cg target/release/fcmsim --per 240000 --function Sim::sense

--per N divides the counts (the run's robot-ticks: robots x seconds x 10); --function keeps
the functions whose name contains the text (their self cost, inlined code included);
--top N lines (60); --chain K shows the K innermost project frames (1). The counts
include set-up; for a per-robot-tick figure of a part, difference two runs as
benches/instructions.sh does. Needs addr2line (binutils) and a build with line tables
(the release profile has them).
"""
import argparse
import collections
import os
import re
import subprocess


def self_costs(path, pattern):
    """Instruction address -> self cost, for functions whose name contains `pattern`."""
    names = {}
    cost = collections.Counter()
    fn = None
    addr = 0
    skip = False

    def name(kind, text):
        m = re.match(r"\((\d+)\)(?: (.*))?", text)
        if not m:
            return text
        key = (kind, m.group(1))
        if m.group(2):
            names[key] = m.group(2)
        return names.get(key, text)

    with open(path) as f:
        for line in f:
            line = line.rstrip("\n")
            if not line:
                continue
            if line.startswith("fn="):
                fn = name("fn", line[3:])
            elif line.startswith("cfn="):
                name("fn", line[4:])
            elif line.startswith(("fl=", "fi=", "fe=", "cfl=", "cfi=", "ob=", "cob=")):
                continue
            elif line.startswith("calls="):
                # The next cost line is the call's inclusive cost, not this function's own.
                skip = True
            elif line[0] in "0123456789+-*":
                parts = line.split()
                a = parts[0]
                if a.startswith("0x"):
                    addr = int(a, 16)
                elif a[0] in "+-":
                    d = int(a[1:], 16) if a[1:].startswith("0x") else int(a[1:])
                    addr += d if a[0] == "+" else -d
                elif a != "*":
                    addr = int(a)
                if skip:
                    skip = False
                    continue
                if fn is not None and pattern in fn and len(parts) >= 3:
                    cost[addr] += int(parts[2])
    return cost


def frames(binary, addrs):
    """Address -> inline chain (innermost first) of `file:line` strings."""
    text = "".join("%x\n" % a for a in addrs)
    out = subprocess.run(
        ["addr2line", "-i", "-a", "-e", binary], input=text, capture_output=True, text=True
    ).stdout
    chains, cur = {}, None
    for line in out.splitlines():
        if line.startswith("0x"):
            cur = int(line, 16)
            chains[cur] = []
        elif cur is not None:
            chains[cur].append(line.split(" (discriminator")[0])
    return chains


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("callgrind_out")
    ap.add_argument("binary")
    ap.add_argument("--per", type=float, default=1.0)
    ap.add_argument("--function", default="")
    ap.add_argument("--top", type=int, default=60)
    ap.add_argument("--chain", type=int, default=1)
    args = ap.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__))) + "/"
    cost = self_costs(args.callgrind_out, args.function)
    chains = frames(args.binary, sorted(cost))
    by_line = collections.Counter()
    for a, c in cost.items():
        ours = [f[len(root):] for f in chains.get(a, []) if f.startswith(root)]
        key = " < ".join(ours[: args.chain]) if ours else "(outside the repository)"
        by_line[key] += c
    total = sum(cost.values())
    print("%.1f in all (%s)" % (total / args.per, args.function or "every function"))
    for key, c in by_line.most_common(args.top):
        print("%8.1f  %s" % (c / args.per, key))


if __name__ == "__main__":
    main()
