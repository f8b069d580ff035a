#!/usr/bin/env python3
"""Where do two inputs of the same drive differ, at the truth?

Takes two data files of one drive whose ranges carry their own satellite
positions (RTKLIB's `_RTK_` file and `fixlag convert`'s output from RINEX,
say) and the drive's truth (`point3` lines). For every range both have
(same time, satellite, system; GLONASS ids 33-56 are RTKLIB's 32 + slot,
301-324 300 + slot), the residual at the truth
    r = pseudorange - |sat - truth| - Sagnac
is taken in each file; their difference a - b, less its median over the
epoch's common satellites (a receiver clock or inter-system bias moves
every range alike), is split per satellite into its mean (a constant:
satellite clock, orbit or a constant part of the atmosphere) and its
spread. It also prints the satellite position difference and its
line-of-sight part, the variances, elevations, and the ranges only one
file has.

    scripts/compare_inputs.py A.txt B.txt GT.txt
    scripts/compare_inputs.py A.txt B.txt GT.txt --shift IN OUT [--sign -1] [--scale 0]
        [--drop R11] [--add R11] [--odometry FILE]

--shift writes IN with every range moved by sign x scale x its satellite's
mean (a diagnostic: with sign +1 on B's ranges, B carries A's per-satellite
constants; --scale 0 copies it unchanged), without the ranges of --drop
satellites, with B's ranges of --add satellites, and with the odom3 lines
of --odometry merged in by time (each line's time written as the first
file's for the same 0.01 s, so the text reader puts them into one epoch). --self-test makes B from A with known per-satellite offsets,
a per-epoch clock and moved satellite positions, and checks they come back.
"""
import argparse
import collections
import math
import random
import sys

OMEGA_E = 7.2921151467e-5
C = 299792458.0


def satellite_key(system, sid):
    if system == 4 and sid > 300:
        sid -= 300
    elif system == 4 and sid > 32:
        sid -= 32
    return (system, sid)


def read_ranges(path):
    """time (0.01 s) -> {(system, slot/prn): (pr, var, x, y, z, el, cn0)}."""
    out = collections.defaultdict(dict)
    with open(path) as f:
        for line in f:
            w = line.split()
            if len(w) < 11 or w[0] != "pseudorange3":
                continue
            key = satellite_key(int(w[8]), int(w[7]))
            out[round(float(w[1]), 2)][key] = tuple(float(v) for v in (w[2], w[3], w[4], w[5], w[6], w[9], w[10]))
    return out


def read_truth(path):
    out = {}
    with open(path) as f:
        for line in f:
            w = line.split()
            if len(w) >= 5 and w[0] == "point3":
                out[round(float(w[1]), 2)] = tuple(float(v) for v in w[2:5])
    return out


def residual(m, x):
    pr, _, sx, sy, sz = m[:5]
    rho = math.dist((sx, sy, sz), x) + OMEGA_E * (sx * x[1] - sy * x[0]) / C
    return pr - rho


def compare(a, b, truth):
    """Per satellite: lists of the epoch-centred residual difference, |dpos|, dLOS, el, var a, var b."""
    per = collections.defaultdict(lambda: collections.defaultdict(list))
    counts = {"both": 0, "only_a": collections.Counter(), "only_b": collections.Counter()}
    for t in sorted(a):
        if t not in b or t not in truth:
            continue
        x = truth[t]
        common = set(a[t]) & set(b[t])
        counts["both"] += len(common)
        for k in set(a[t]) - set(b[t]):
            counts["only_a"][k] += 1
        for k in set(b[t]) - set(a[t]):
            counts["only_b"][k] += 1
        if len(common) < 4:
            continue
        d = {k: residual(a[t][k], x) - residual(b[t][k], x) for k in common}
        med = sorted(d.values())[len(d) // 2]
        for k in common:
            A, B = a[t][k], b[t][k]
            u = [A[2] - x[0], A[3] - x[1], A[4] - x[2]]
            n = math.sqrt(sum(q * q for q in u))
            dp = [A[2] - B[2], A[3] - B[3], A[4] - B[4]]
            s = per[k]
            s["res"].append(d[k] - med)
            s["pos"].append(math.sqrt(sum(q * q for q in dp)))
            s["los"].append(sum(p * q / n for p, q in zip(dp, u)))
            s["el"].append(A[5])
            s["var_a"].append(A[1])
            s["var_b"].append(B[1])
    return per, counts


def mean(v):
    return sum(v) / len(v)


def spread(v):
    m = mean(v)
    return math.sqrt(sum((q - m) ** 2 for q in v) / len(v))


def offsets(per):
    return {k: mean(s["res"]) for k, s in per.items()}


def parse_satellite(name):
    return ({"G": 1, "R": 4, "E": 8, "C": 32, "J": 16}[name[0]], int(name[1:]))


def shift_file(inp, out, off, sign, drop=(), add_from=None, add=(), odometry=None):
    """Writes inp's pseudorange3 (and odom3) lines, shifted, filtered, merged by time."""
    rows, canonical = [], {}

    def take(path, source, keep):
        with open(path) as f:
            for n, line in enumerate(f):
                w = line.split()
                if not w or w[0] not in ("pseudorange3", "odom3"):
                    continue
                if w[0] == "pseudorange3":
                    if len(w) < 11:
                        continue
                    key = satellite_key(int(w[8]), int(w[7]))
                    if not keep(key):
                        continue
                    w[2] = repr(float(w[2]) + sign * off.get(key, 0.0))
                elif source != 2:
                    continue
                t = round(float(w[1]), 2)
                w[1] = canonical.setdefault(t, w[1])
                rows.append((float(w[1]), 0 if w[0] == "odom3" else 1, source, n, " ".join(w) + "\n"))

    take(inp, 0, lambda k: k not in drop)
    if add_from:
        take(add_from, 1, lambda k: k in add)
    if odometry:
        take(odometry, 2, lambda k: False)
    rows.sort()
    with open(out, "w") as o:
        o.writelines(r[4] for r in rows)


def self_test():
    rng = random.Random(3)
    truth, a, b = {}, collections.defaultdict(dict), collections.defaultdict(dict)
    known = {(1, p): rng.uniform(-3, 3) for p in (2, 5, 9, 12, 17, 23)}
    known.update({(4, s): rng.uniform(-3, 3) for s in (1, 4, 11)})
    sats = {k: [rng.uniform(-2e7, 2e7), rng.uniform(-2e7, 2e7), rng.uniform(1e7, 2.2e7)] for k in known}
    for i in range(200):
        t = round(0.2 * i, 2)
        x = (3785108.0 + 0.5 * i, 899901.0, 5037234.0)
        truth[t] = x
        clock = rng.uniform(-50, 50)
        for k, s in sats.items():
            pos = (s[0] + 10 * i, s[1], s[2])
            m = (math.dist(pos, x) + OMEGA_E * (pos[0] * x[1] - pos[1] * x[0]) / C + rng.gauss(0, 5), 25.0, *pos,
                 45.0, 40.0)
            a[t][k] = m
            # B: its satellite moved 2 m (and its range with it: no residual change), plus the offset.
            moved = (pos[0] + 2.0, pos[1], pos[2])
            rho_b = math.dist(moved, x) + OMEGA_E * (moved[0] * x[1] - moved[1] * x[0]) / C
            rho_a = math.dist(pos, x) + OMEGA_E * (pos[0] * x[1] - pos[1] * x[0]) / C
            b[t][k] = (m[0] + rho_b - rho_a - known[k] + clock, 25.0, *moved, 45.0, 40.0)
    per, _ = compare(a, b, truth)
    off = offsets(per)
    ref = sorted(known.values())[len(known) // 2]
    # Offsets come back up to one common constant (the epoch median's).
    common = mean([off[k] - known[k] for k in known])
    worst = max(abs(off[k] - known[k] - common) for k in known)
    pos_ok = all(abs(mean(per[k]["pos"]) - 2.0) < 1e-6 for k in known)
    ok = worst < 0.05 and pos_ok
    print(f"self-test: per-satellite offsets recovered to {worst:.3f} m (reference {ref:.2f}), satellite moves "
          f"{'found' if pos_ok else 'NOT found'}: {'ok' if ok else 'FAILED'}")
    return 0 if ok else 1


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="*", help="A B TRUTH")
    ap.add_argument("--shift", nargs=2, metavar=("IN", "OUT"), help="write IN with the per-satellite means applied")
    ap.add_argument("--sign", type=float, default=1.0)
    ap.add_argument("--scale", type=float, default=1.0, help="times the means (0: none)")
    ap.add_argument("--drop", action="append", default=[], help="leave this satellite out (G12, R11)")
    ap.add_argument("--add", action="append", default=[], help="add B's ranges of this satellite")
    ap.add_argument("--odometry", help="merge this file's odom3 lines")
    ap.add_argument("--self-test", action="store_true")
    args = ap.parse_args()
    if args.self_test:
        return self_test()
    if len(args.files) != 3:
        ap.error("give A B TRUTH, or --self-test")
    a, b, truth = read_ranges(args.files[0]), read_ranges(args.files[1]), read_truth(args.files[2])
    per, counts = compare(a, b, truth)
    print(f"ranges in both: {counts['both']}; only in A: {sum(counts['only_a'].values())} "
          f"{dict(counts['only_a'])}; only in B: {sum(counts['only_b'].values())} {dict(counts['only_b'])}")
    print("| sat | ranges | elevation deg | position diff. m | along the line of sight m | residual A - B m, mean / spread | variance A / B m² |")
    print("|---|---|---|---|---|---|---|")
    for k in sorted(per):
        s = per[k]
        name = {1: "G", 4: "R", 8: "E", 32: "C", 16: "J"}.get(k[0], "?") + f"{k[1]:02d}"
        print(f"| {name} | {len(s['res'])} | {mean(s['el']):.1f} | {mean(s['pos']):.2f} | {mean(s['los']):.2f} | "
              f"{mean(s['res']):+.2f} / {spread(s['res']):.2f} | {mean(s['var_a']):.0f} / {mean(s['var_b']):.0f} |")
    if args.shift:
        shift_file(args.shift[0], args.shift[1], offsets(per), args.sign * args.scale,
                   {parse_satellite(x) for x in args.drop}, args.files[1], {parse_satellite(x) for x in args.add},
                   args.odometry)
    return 0


if __name__ == "__main__":
    sys.exit(main())
