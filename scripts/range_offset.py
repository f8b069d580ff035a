#!/usr/bin/env python3
"""Where do a drive's strong-signal pseudoranges put the receiver, relative to
its ground truth?

For the ranges least likely to be NLOS (C/N0 and elevation above the given
limits) it takes the residual d = rho - |s - p_truth| - Sagnac - clock - ISB,
with the clock of each epoch the median over its strong ranges of the
reference constellation and the ISB the median over the drive, and prints
the median d per 45 degree azimuth sector. It then fits the offset (east,
north, up) of the position these ranges see, over the drive and per heading
quadrant: d = -(offset . line of sight) + a constant per epoch and
constellation (clock and ISB, removed by demeaning each group). An offset that no heading rotates is not a lever arm and
no kernel can remove it: every estimator built on these ranges inherits it.

    scripts/range_offset.py data/Berlin_Potsdamer_Platz_Input.txt data/Berlin_Potsdamer_Platz_GT.txt

--self-test replaces every range by one made at the truth moved by a known
offset (with a clock and an ISB) and checks that the fit returns it.
"""
import argparse
import collections
import math
import statistics

OMEGA_E = 7.2921151467e-5
C = 299792458.0


def geodetic_latitude(p):
    """WGS84 geodetic latitude of an ECEF point (rad), by fixed-point iteration."""
    a, e2 = 6378137.0, 6.69437999014e-3
    r = math.hypot(p[0], p[1])
    lat = math.atan2(p[2], r * (1 - e2))
    for _ in range(5):
        n = a / math.sqrt(1 - e2 * math.sin(lat) ** 2)
        h = r / math.cos(lat) - n
        lat = math.atan2(p[2], r * (1 - e2 * n / (n + h)))
    return lat


def enu_basis(p):
    lon = math.atan2(p[1], p[0])
    lat = geodetic_latitude(p)
    east = (-math.sin(lon), math.cos(lon), 0.0)
    north = (-math.sin(lat) * math.cos(lon), -math.sin(lat) * math.sin(lon), math.cos(lat))
    up = (math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat))
    return east, north, up


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def solve(rows):
    """Least squares d = -(o . los) + c_g for the offset o (east, north, up),
    one constant c_g per group g (epoch, constellation): each group is
    demeaned, which eliminates its constant exactly."""
    groups = collections.defaultdict(list)
    for r in rows:
        groups[r[4]].append(r)
    a, y = [], []
    for g in groups.values():
        if len(g) < 2:
            continue
        mean = [sum(r[k] for r in g) / len(g) for k in range(4)]
        for r in g:
            a.append([-(r[0] - mean[0]), -(r[1] - mean[1]), -(r[2] - mean[2])])
            y.append(r[3] - mean[3])
    n = 3
    m = [[sum(row[i] * row[j] for row in a) for j in range(n)] for i in range(n)]
    v = [sum(row[i] * yk for row, yk in zip(a, y)) for i in range(n)]
    for i in range(n):
        for j in range(i + 1, n):
            f = m[j][i] / m[i][i]
            for k in range(i, n):
                m[j][k] -= f * m[i][k]
            v[j] -= f * v[i]
    x = [0.0] * n
    for i in reversed(range(n)):
        x[i] = (v[i] - sum(m[i][k] * x[k] for k in range(i + 1, n))) / m[i][i]
    return x


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("data")
    ap.add_argument("truth")
    ap.add_argument("--cn0", type=float, default=42.0, help="minimum C/N0, dBHz")
    ap.add_argument("--elevation", type=float, default=25.0, help="minimum elevation, deg")
    ap.add_argument("--self-test", action="store_true", help="fit ranges made with a known offset instead")
    args = ap.parse_args()
    known = (2.0, 5.0, -3.0)

    truth = {}
    for line in open(args.truth):
        w = line.split()
        if w and w[0] == "point3":
            truth[round(float(w[1]), 3)] = tuple(map(float, w[2:5]))
    times = sorted(truth)
    index = {t: i for i, t in enumerate(times)}

    strong = []
    reference = None
    for line in open(args.data):
        w = line.split()
        if not w or w[0] != "pseudorange3":
            continue
        t = round(float(w[1]), 3)
        system = int(w[8])
        reference = system if reference is None else reference
        if t not in truth or float(w[10]) < args.cn0 or float(w[9]) < args.elevation:
            continue
        p, s = truth[t], tuple(map(float, w[4:7]))
        geometric = math.dist(s, p) + OMEGA_E / C * (s[0] * p[1] - s[1] * p[0])
        rho = float(w[2])
        if args.self_test:
            east, north, up = enu_basis(p)
            q = [p[k] + known[0] * east[k] + known[1] * north[k] + known[2] * up[k] for k in range(3)]
            rho = math.dist(s, q) + OMEGA_E / C * (s[0] * q[1] - s[1] * q[0]) + 100 * math.sin(t) + 7 * (system != reference)
        strong.append({"t": t, "sys": system, "s": s, "d": rho - geometric})

    by_epoch = collections.defaultdict(list)
    for m in strong:
        by_epoch[m["t"]].append(m)
    clock = {t: statistics.median(m["d"] for m in ms if m["sys"] == reference)
             for t, ms in by_epoch.items() if any(m["sys"] == reference for m in ms)}
    isb = collections.defaultdict(list)
    for m in strong:
        if m["t"] in clock and m["sys"] != reference:
            isb[m["sys"]].append(m["d"] - clock[m["t"]])
    isb = {k: statistics.median(v) for k, v in isb.items()}
    isb[reference] = 0.0

    sectors = collections.defaultdict(list)
    quadrants = collections.defaultdict(list)
    for m in strong:
        if m["t"] not in clock or m["sys"] not in isb:
            continue
        d = m["d"] - clock[m["t"]] - isb[m["sys"]]
        p = truth[m["t"]]
        east, north, up = enu_basis(p)
        los = [m["s"][k] - p[k] for k in range(3)]
        r = math.sqrt(dot(los, los))
        los = [x / r for x in los]
        le, ln, lu = dot(los, east), dot(los, north), dot(los, up)
        sectors[int((math.degrees(math.atan2(le, ln)) % 360) // 45)].append(d)
        i = index[m["t"]]
        if 0 < i < len(times) - 1:
            step = [truth[times[i + 1]][k] - truth[times[i - 1]][k] for k in range(3)]
            ve, vn = dot(step, east), dot(step, north)
            if math.hypot(ve, vn) > 0.2:  # moving: the heading is defined
                heading = math.degrees(math.atan2(vn, ve)) % 360  # from east towards north
                quadrants[int(((heading + 45) % 360) // 90)].append((le, ln, lu, d, (m["t"], m["sys"])))

    n = sum(len(v) for v in sectors.values())
    print(f"{n} strong ranges (C/N0 >= {args.cn0:g} dBHz, elevation >= {args.elevation:g} deg)")
    print("median residual (measured - truth geometry - clock - ISB) by satellite azimuth:")
    for k in sorted(sectors):
        print(f"  azimuth {45 * k:3d}-{45 * k + 45:3d} deg: {statistics.median(sectors[k]):6.2f} m  ({len(sectors[k])} ranges)")
    names = ["east", "north", "west", "south"]
    print("offset of the position these ranges fit, from the truth (east, north, up), m:")
    for k in sorted(quadrants):
        o = solve(quadrants[k])
        print(f"  heading {names[k]:5s}: {o[0]:6.2f} {o[1]:6.2f} {o[2]:6.2f}  ({len(quadrants[k])} ranges)")
    o = solve([r for q in quadrants.values() for r in q])
    print(f"  all moving  : {o[0]:6.2f} {o[1]:6.2f} {o[2]:6.2f}")
    if args.self_test:
        error = max(abs(x - k) for x, k in zip(o, known))
        print(f"self-test: made with {known}, fitted to within {error:.2e} m: {'ok' if error < 1e-3 else 'FAILED'}")
        raise SystemExit(0 if error < 1e-3 else 1)


if __name__ == "__main__":
    main()
