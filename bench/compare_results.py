#!/usr/bin/env python3
"""Compare two suites' results.csv, row by row and column by column (issue 33's check that a
faster build gives the same suite).

Every text field must be equal. A numeric field, printed to 6 significant digits, passes when
the two differ by at most one unit in its 6th digit (rounding), or by at most 1e-6 of the
largest magnitude of its column: a value that is rounding noise of a larger one, such as the
synchronization error of two identical tables (1e-9 %), carries no digits of its own.

usage: compare_results.py OLD/results.csv NEW/results.csv
exit 0 when every field passes, 1 otherwise; prints the worst numeric difference per column.
compare(old_text, new_text) does the same for a caller (python/tests use it).
"""
import csv
import math
import sys


def rows_of(text):
    rows = list(csv.reader(text.splitlines()))
    return rows[0], rows[1:]


def number(text):
    try:
        v = float(text)
    except ValueError:
        return None
    return v if math.isfinite(v) else None


def compare(old_text, new_text):
    """(failures, worst, differing): a line per field beyond rounding, the worst difference
    per column (units of the 6th digit, row, old, new) and the count of rows that differ."""
    head_a, rows_a = rows_of(old_text)
    head_b, rows_b = rows_of(new_text)
    if head_a != head_b:
        return ["the columns differ"], {}, 0
    if len(rows_a) != len(rows_b):
        return [f"{len(rows_a)} rows against {len(rows_b)}"], {}, 0
    scale = [0.0] * len(head_a)
    for row in rows_a:
        for c, t in enumerate(row):
            v = number(t)
            if v is not None and c < len(scale):
                scale[c] = max(scale[c], abs(v))
    worst = {}
    failures = []
    for r, (ra, rb) in enumerate(zip(rows_a, rows_b)):
        if len(ra) != len(rb):
            failures.append(f"row {r}: a field count differs")
            continue
        for c, (ta, tb) in enumerate(zip(ra, rb)):
            if ta == tb:
                continue
            va, vb = number(ta), number(tb)
            if va is None or vb is None:
                failures.append(f"row {r} {head_a[c]}: '{ta}' against '{tb}'")
                continue
            big = max(abs(va), abs(vb))
            unit = 10.0 ** (math.floor(math.log10(big)) - 5) if big > 0 else 0.0
            units = abs(va - vb) / unit if unit > 0 else 0.0
            noise = abs(va - vb) <= 1e-6 * scale[c]
            if units > worst.get(head_a[c], (0.0,))[0]:
                worst[head_a[c]] = (units, r, ta, tb)
            if units > 1.0 + 1e-9 and not noise:
                failures.append(f"row {r} {head_a[c]}: {ta} against {tb} ({units:.1f} units of the 6th digit)")
    differing = sum(1 for ra, rb in zip(rows_a, rows_b) if ra != rb)
    return failures, worst, differing


def main():
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    with open(sys.argv[1], newline="") as f:
        old = f.read()
    with open(sys.argv[2], newline="") as f:
        new = f.read()
    failures, worst, differing = compare(old, new)
    for line in failures:
        print(line)
    print(f"{len(rows_of(old)[1])} rows, {differing} with a field that differs; worst difference per column:")
    for name, (units, r, ta, tb) in sorted(worst.items()):
        print(f"  {name}: {units:.2f} units of the 6th digit (row {r}: {ta} -> {tb})")
    print("PASS" if not failures else f"FAIL: {len(failures)} fields beyond rounding")
    return 0 if not failures else 1


if __name__ == "__main__":
    sys.exit(main())
