"""Batch grading throughput: generated submissions (correct, wrong and stub) graded with
-j 1 and -j 2. Run:  python bench/batch.py [COUNT] [QUESTIONS]"""

import os
import shutil
import subprocess
import sys
import tempfile
import time

from _timing import ROOT

if __name__ == "__main__":
    count = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    questions = sys.argv[2] if len(sys.argv) > 2 else ""
    with tempfile.TemporaryDirectory() as scratch:
        sys.path.insert(0, os.path.join(ROOT, "tests", "fixtures"))
        from variants import variant  # the buggy variants of the reference

        wrong = os.path.join(scratch, "wrong")
        shutil.copytree(os.path.join(ROOT, "reference"), wrong)
        file, source = variant("vi_buggy", "in_place")
        with open(os.path.join(wrong, file), "w", encoding="utf-8") as handle:
            handle.write(source)
        sources = [os.path.join(ROOT, "reference"), wrong, os.path.join(ROOT, "student")]
        subs = os.path.join(scratch, "subs")
        for index in range(count):
            shutil.copytree(sources[index % 3], os.path.join(subs, f"s{index:03d}"))
        for jobs in (1, 2):
            gradebook = os.path.join(scratch, f"grades-{jobs}.csv")
            command = [
                sys.executable,
                "-m",
                "autograder",
                "batch",
                subs,
                "--csv",
                gradebook,
                "-j",
                str(jobs),
            ] + (["-q", questions] if questions else [])
            started = time.perf_counter()
            subprocess.run(command, cwd=ROOT, check=True, capture_output=True)
            minutes = (time.perf_counter() - started) / 60
            what = f"questions {questions}" if questions else "every question"
            print(f"batch of {count} ({what}), -j {jobs}: {count / minutes:.1f} submissions/min")
