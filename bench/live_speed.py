"""The live tests' work, timed side by side with another revision:

    python bench/live_speed.py [--repeat N] [--against REV] [TEST ...]

For each live test (default: every stored one; or ``q9/02-live-forwards`` and the like)
the worker's side of the test (the kind's ``work`` with the reference agent, in one
process, no sandbox) runs ``--repeat`` times in this tree and, interleaved, in a copy of
git revision REV (``git archive``). It prints the least CPU time of each (the steadier
figure on a shared machine), the ratio, and whether the answers are the same (a digest
of the worker's answer: the same trajectory gives the same bytes).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

from _timing import ROOT
from speed import export

LIVE = [
    "q7/03-live-corridor",
    "q7/04-live-cliff",
    "q9/02-live-forwards",
    "q9/03-live-backwards",
    "q14/03-live-discount-grid",
    "q15/01-smallGrid",
    "q16/03-live-mediumGrid",
]

# Run in the tree being timed (its own modules first on the path): the test's work,
# repeated; one line of JSON with the CPU times and a digest of the answer.
PROBE = """
import hashlib, json, os, sys, time
root, test, repeat = sys.argv[1], sys.argv[2], int(sys.argv[3])
sys.path.insert(0, root)
os.chdir(root)
from autograder import kinds
from autograder.sandbox.child import Context
with open(os.path.join(root, "test_cases", test + ".json"), encoding="utf-8") as handle:
    data = json.load(handle)
kind = kinds.get(data["kind"])
reference = os.path.join(root, "reference")
times, digests = [], set()
for _ in range(repeat):
    started = time.process_time()
    answer = kind.work(kind.payload(data), Context(reference))
    times.append(time.process_time() - started)
    digests.add(hashlib.sha256(json.dumps(answer, sort_keys=True).encode()).hexdigest()[:12])
print(json.dumps({"cpu": times, "digests": sorted(digests)}))
"""


def probe(root: str, test: str, repeat: int) -> dict:
    done = subprocess.run(
        [sys.executable, "-c", PROBE, root, test, str(repeat)],
        capture_output=True,
        text=True,
        check=False,
    )
    if done.returncode != 0:
        raise SystemExit(f"{test} in {root} failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.splitlines()[-1])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("tests", nargs="*", default=LIVE)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--against", metavar="REV")
    args = parser.parse_args()
    load = os.getloadavg()[0]
    print(f"machine: {os.cpu_count()} cores, load {load:.1f}; least CPU time of {args.repeat}")
    with tempfile.TemporaryDirectory() as scratch:
        baseline = export(args.against, scratch) if args.against else None
        header = f"{'test':<28} {'now':>9}"
        if baseline:
            header += f" {args.against:>9} {'ratio':>7}  same answer"
        print(header)
        total_now = total_then = 0.0
        for test in args.tests:
            now = probe(ROOT, test, args.repeat)
            line = f"{test:<28} {min(now['cpu']):8.3f}s"
            total_now += min(now["cpu"])
            if baseline:
                then = probe(baseline, test, args.repeat)
                total_then += min(then["cpu"])
                same = "yes" if now["digests"] == then["digests"] else "NO"
                ratio = min(then["cpu"]) / min(now["cpu"])
                line += f" {min(then['cpu']):8.3f}s {ratio:6.2f}x  {same}"
            print(line, flush=True)
        line = f"{'sum':<28} {total_now:8.3f}s"
        if baseline:
            line += f" {total_then:8.3f}s {total_then / total_now:6.2f}x"
        print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
