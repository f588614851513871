#!/usr/bin/env python3
"""Summarises the last ctest run of a build folder: why tests were skipped, and the counts.

    summary.py BUILD_DIR [--since EPOCH_SECONDS]

Reads BUILD_DIR/Testing/Temporary/LastTest.log (ctest's full log; a test retried by the
preset's repeat counts with its last result). Prints each skip reason with how many tests gave
it, then one closing line "tests: N passed, N failed, N skipped". With --since, a log older
than that time is stale (the build or configure failed before ctest ran): it says so and exits 1.
"""

import collections
import os
import re
import sys


def main(argv):
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    log = os.path.join(argv[1], "Testing", "Temporary", "LastTest.log")
    since = float(argv[argv.index("--since") + 1]) if "--since" in argv else None
    if not os.path.exists(log) or (since is not None and os.path.getmtime(log) < since):
        print(f"summary.py: no ctest log of this run in {argv[1]}: ctest did not run")
        return 1
    with open(log, encoding="utf-8", errors="replace") as f:
        text = f.read()
    # One block per test run: "<i>/<n> Testing: <name>" ... "Test Passed." / "Test Failed.".
    blocks = re.split(r"^\d+/\d+ Testing: ", text, flags=re.M)[1:]
    last = {}
    for block in blocks:
        name = block.split("\n", 1)[0].split("  #", 1)[0].strip()
        last[name] = block
    passed, failed = 0, 0
    reasons = collections.Counter()
    for name, block in last.items():
        if re.search(r"^Test Failed\.", block, flags=re.M):
            failed += 1
        elif "Skip regular expression found" in block:
            m = re.search(r": Skipped\n(.*)\n", block)
            reasons[m.group(1).strip() if m else "(no reason given)"] += 1
        elif re.search(r"^(Test Passed\.|Test Pass Reason:)", block, flags=re.M):
            passed += 1  # the second: passed by a PASS_REGULAR_EXPRESSION
        else:
            failed += 1  # timed out, crashed, or not finished
    skipped = sum(reasons.values())
    if skipped:
        print(f"Skipped tests ({skipped}), by reason:")
        for reason, count in reasons.most_common():
            print(f"  {count:4d}  {reason}")
    print(f"tests: {passed} passed, {failed} failed, {skipped} skipped")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
