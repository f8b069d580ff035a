#!/usr/bin/env python3
"""How do two preprocessings of the same drive differ, satellite by satellite?

Takes two data files of one drive (the receiver's own pseudoranges and
RTKLIB's, say) and, for every pseudorange both have (same time, satellite
and constellation), the difference a - b, and fits it as a constant offset
per satellite plus a clock per epoch and constellation (a clock or ISB
difference moves every range of an epoch alike), by least squares; each
constellation's offsets are given with median 0. It prints each satellite's
offset and the spread of its differences about the fit. A satellite whose offset stands metres from zero with
a small spread carries a constant offset in one of the two files (satellite
clock, orbit or atmosphere model): a constant per-satellite offset looks,
to any estimator, like a position offset, so no kernel can remove it.

    scripts/compare_ranges.py data/Berlin_Potsdamer_Platz_Input.txt data/Berlin_Potsdamer_Platz_RTK_Input.txt

--self-test makes the second file from the first with known per-satellite
offsets (and a per-epoch clock) and checks that they come back.
"""
import argparse
import collections
import random
import statistics
import sys


def read(path):
    """(time, id, system) -> (pseudorange, elevation) of a data file."""
    out = {}
    with open(path) as f:
        for line in f:
            w = line.split()
            if len(w) < 11 or w[0] != "pseudorange3":
                continue
            out[(round(float(w[1]), 3), int(w[7]), int(w[8]))] = (float(w[2]), float(w[9]))
    return out


def compare(a, b, iterations=100):
    """Per satellite (id, system): its offset and the list of its residual
    differences. Fits d(t, sat) = offset(sat) + clock(t, system) by least
    squares (alternating means); each constellation's offsets have median 0,
    since a common shift is a clock difference."""
    diffs = {}
    for key in a.keys() & b.keys():
        t, sat, system = key
        diffs[key] = a[key][0] - b[key][0]
    offset = collections.defaultdict(float)
    clock = {}
    for _ in range(iterations):
        groups = collections.defaultdict(list)
        for (t, sat, system), d in diffs.items():
            groups[(t, system)].append(d - offset[(sat, system)])
        clock = {g: statistics.fmean(v) for g, v in groups.items()}
        groups = collections.defaultdict(list)
        for (t, sat, system), d in diffs.items():
            groups[(sat, system)].append(d - clock[(t, system)])
        offset = collections.defaultdict(float, {s: statistics.fmean(v) for s, v in groups.items()})
    for system in {s for _, s in offset}:
        m = statistics.median(o for (_, s), o in offset.items() if s == system)
        for key in [k for k in offset if k[1] == system]:
            offset[key] -= m
    residuals = collections.defaultdict(list)
    for (t, sat, system), d in diffs.items():
        residuals[(sat, system)].append(d - clock[(t, system)] - offset[(sat, system)])
    return offset, residuals


def self_test(a):
    rng = random.Random(5)
    satellites = sorted({(k[1], k[2]) for k in a})
    made = {s: rng.uniform(-4, 4) for s in satellites}
    clock = {}
    b = {}
    for key, (rho, el) in a.items():
        c = clock.setdefault((key[0], key[2]), rng.uniform(-1e5, 1e5))
        b[key] = (rho - made[(key[1], key[2])] - c, el)
    offset, _ = compare(a, b, iterations=400)
    worst = 0.0
    for system in {s for _, s in satellites}:
        sats = [s for s in satellites if s[1] == system]
        m = statistics.median(made[s] for s in sats)  # the fit's gauge: median 0
        worst = max(worst, max(abs(offset[s] - (made[s] - m)) for s in sats))
    return worst


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("a", help="first data file")
    ap.add_argument("b", nargs="?", help="second data file of the same drive")
    ap.add_argument("--self-test", action="store_true", help="make b from a with known offsets instead")
    args = ap.parse_args()
    a = read(args.a)
    if args.self_test:
        worst = self_test(a)
        ok = worst < 1e-3
        print(f"self-test: known per-satellite offsets recovered to within {worst:.3f} m: {'ok' if ok else 'FAILED'}")
        raise SystemExit(0 if ok else 1)
    if not args.b:
        ap.error("give two data files, or --self-test")
    b = read(args.b)
    common = a.keys() & b.keys()
    print(f"{len(a)} and {len(b)} pseudoranges, {len(common)} in both")
    offset, residuals = compare(a, b)
    print("per satellite: the constant offset of a - b, beyond each epoch's clock (m), and the spread about it:")
    print("  system  id  ranges  offset  spread")
    shown = []
    for (sat, system) in sorted(offset, key=lambda s: (s[1], s[0])):
        r = residuals[(sat, system)]
        if len(r) < 20:
            continue
        shown.append(abs(offset[(sat, system)]))
        print(f"  {system:6d} {sat:3d}  {len(r):6d}  {offset[(sat, system)]:6.2f}  {statistics.pstdev(r):6.2f}")
    if shown:
        print(f"median |offset| over these satellites: {statistics.median(shown):.2f} m, largest {max(shown):.2f} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
