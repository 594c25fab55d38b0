"""Where the compiled loop spends its time, sampled by Linux perf inside numba's machine code.

    PYTHONPATH=src python benchmarks/profile_native.py [--scenario case2-moderate]
        [--controller bhosm] [--seconds 10] [--top 25]

``profile_step.py`` times each part in its own loop; this samples the real loop as ``simulate``
runs it, so it also sees what no part timing shows (numba's reference counting, libm calls,
the cost of calls between compiled functions). perf cannot name JIT code by itself, so a child
process compiles the loop into an empty numba cache (the linked module then lives in memory),
writes the address of every function of the loop's library and runs metrics-only runs, while
this process records it with ``perf record -p`` and maps each sample to the function whose code
starts nearest below it. Needs the ``perf`` tool and permission to attach (perf_event_paranoid
<= 1 or root); the child's compilation takes about a minute.
"""

from __future__ import annotations

import argparse
import bisect
import collections
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

CHILD = r"""
import json, os, sys, time
from aardock.io.scenario import load_scenario
from aardock.sim import build, simulate
from aardock.sim.loop import run_loop
scenario, controller, marker, symfile = sys.argv[1:5]
scn = load_scenario(scenario)
setup = build(scn)
simulate(scn, controller, setup=setup, log=False)
lib = run_loop.overloads[run_loop.signatures[0]].library
syms = {}
for f in lib._final_module.functions:  # numba's code library of the loop, linked callees included
    if not f.is_declaration:
        addr = lib.get_pointer_to_function(f.name)
        if addr:
            syms[f.name] = addr
with open(symfile, "w") as fh:
    json.dump(syms, fh)
with open(marker, "w") as fh:
    fh.write(str(os.getpid()))
t_end = time.time() + float(sys.argv[5])
while time.time() < t_end:
    simulate(scn, controller, setup=setup, log=False)
"""


def demangle(name: str) -> str:
    """module.function of a numba symbol (_ZN<len>name<len>name...), else the name itself."""
    if not name.startswith("_ZN"):
        return name
    s, parts = name[3:], []
    while s and s[0].isdigit():
        j = 0
        while s[j].isdigit():
            j += 1
        n = int(s[:j])
        parts.append(s[j:j + n])
        s = s[j + n:]
    parts = [p for p in parts if p != "cpython"]
    return ".".join(parts[-2:]) if parts else name


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default="case2-moderate")
    ap.add_argument("--controller", default="bhosm")
    ap.add_argument("--seconds", type=float, default=10.0, help="length of the recording (1 to 120 s)")
    ap.add_argument("--top", type=int, default=25)
    a = ap.parse_args()
    if not 1.0 <= a.seconds <= 120.0:
        sys.exit(f"--seconds = {a.seconds}: must be between 1 and 120")
    perf = shutil.which("perf")
    if perf is None:
        sys.exit("profile_native: the 'perf' tool is not installed (linux-tools); nothing was run")
    work = tempfile.mkdtemp(prefix="aardock-perf-")
    marker, symfile = os.path.join(work, "ready"), os.path.join(work, "symbols.json")
    env = dict(os.environ, NUMBA_CACHE_DIR=os.path.join(work, "numba-cache"))
    child = subprocess.Popen([sys.executable, "-c", CHILD, a.scenario, a.controller, marker, symfile,
                              str(a.seconds + 30.0)], env=env)
    try:
        print("compiling the loop in a fresh cache (about a minute)...", file=sys.stderr, flush=True)
        while not os.path.exists(marker):
            if child.poll() is not None:
                sys.exit(f"profile_native: the run process stopped (exit {child.returncode}) before it was ready")
            time.sleep(1.0)
        data = os.path.join(work, "perf.data")
        rec = subprocess.run([perf, "record", "-q", "-F", "2000", "-o", data, "-p", str(child.pid), "--",
                              "sleep", str(a.seconds)], capture_output=True, text=True)
        if rec.returncode != 0 or not os.path.exists(data):
            why = (rec.stderr.strip().splitlines() or [f"exit {rec.returncode}"])[-1]
            sys.exit(f"profile_native: perf record failed: {why}")
        script = subprocess.run([perf, "script", "-i", data, "-F", "ip,sym"], capture_output=True, text=True)
    finally:
        child.kill()
        child.wait()
    with open(symfile) as fh:
        syms = sorted((addr, name) for name, addr in json.load(fh).items())
    starts = [s for s, _ in syms]
    counts: collections.Counter = collections.Counter()
    total = 0
    for line in script.stdout.splitlines():
        fields = line.split(None, 1)
        if not fields:
            continue
        total += 1
        sym = fields[1].strip() if len(fields) > 1 else "[unknown]"
        if sym not in ("[unknown]", ""):
            counts[f"native: {sym}"] += 1
            continue
        i = bisect.bisect_right(starts, int(fields[0], 16)) - 1
        counts[demangle(syms[i][1]) if i >= 0 else "unknown"] += 1
    shutil.rmtree(work, ignore_errors=True)
    if not total:
        sys.exit("profile_native: perf recorded no samples")
    print(f"{a.scenario}, {a.controller}: {total} samples over {a.seconds:g} s of metrics-only runs")
    print("| share | function (numba module.function, or native library symbol) |")
    print("|---|---|")
    for name, n in counts.most_common(a.top):
        print(f"| {100 * n / total:.1f} % | {name} |")


if __name__ == "__main__":
    main()
