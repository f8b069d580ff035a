#!/usr/bin/env python3
"""Where a static station's code solution is biased, from its own files.

An independent check of fixlag's front-end (no fixlag code used): reads a
RINEX 2 GPS observation file and its navigation file, models every range at
the station's known coordinates (Keplerian broadcast orbit, satellite clock
with relativity, Sagnac, Saastamoinen; Klobuchar and TGD for single
frequency) and prints

  * the per-epoch least-squares position error (ENU, median over epochs) of
    C1 with Klobuchar, P2 with Klobuchar scaled to L2, and the
    ionosphere-free C1/P2 combination;
  * the same after removing each satellite's mean residual over the file
    (what constant per-satellite errors account for);
  * a float solution of the ionosphere-free carrier phase over the whole
    file (position, a clock per epoch, one constant per satellite arc): it
    shares geometry, orbits, troposphere, antenna and truth with the code
    but not the code's own biases;
  * each satellite's mean code residual (the epoch's mean removed), so that
    two stations can be compared: satellite-side errors repeat, site errors
    (multipath, antenna) do not.

  scripts/static_code_biases.py OBS NAV X Y Z [OBS2 NAV2 X2 Y2 Z2]

Used for docs/gnss_frontend.md (GEONET 0759/3040). Plain Python 3, no
packages.
"""
import math
import statistics
import sys

C = 299792458.0
MU = 3.986005e14
OMEGA_E = 7.2921151467e-5
F_REL = -4.442807633e-10
F1, F2 = 1575.42e6, 1227.60e6
GAMMA = (F1 / F2) ** 2


def number(text):
    text = text.strip().replace("D", "E").replace("d", "e")
    return float(text) if text else 0.0


def seconds_of_week(year, month, day, hour, minute, second):
    # days since the GPS epoch 1980-01-06 by the civil-to-days formula
    def days(y, m, d):
        if m <= 2:
            y, m = y - 1, m + 12
        return 365 * y + y // 4 - y // 100 + y // 400 + (153 * (m - 3) + 2) // 5 + d
    total = (days(year, month, day) - days(1980, 1, 6)) * 86400 + hour * 3600 + minute * 60 + second
    return total % 604800, total // 604800


def read_nav(path):
    lines = open(path).read().splitlines()
    i, alpha, beta = 0, [0.0] * 4, [0.0] * 4
    while "END OF HEADER" not in lines[i]:
        if "ION ALPHA" in lines[i]:
            alpha = [number(lines[i][2 + 12 * k:14 + 12 * k]) for k in range(4)]
        if "ION BETA" in lines[i]:
            beta = [number(lines[i][2 + 12 * k:14 + 12 * k]) for k in range(4)]
        i += 1
    i += 1
    records = {}
    while i + 7 < len(lines):
        head = lines[i]
        prn = int(head[0:2])
        y, mo, d, h, mi = (int(head[3 + 3 * k:5 + 3 * k]) for k in range(5))
        toc, _ = seconds_of_week(2000 + y if y < 80 else 1900 + y, mo, d, h, mi, number(head[17:22]))
        v = [number(head[22 + 19 * k:41 + 19 * k]) for k in range(3)]
        for j in range(1, 8):
            v += [number(lines[i + j][3 + 19 * k:22 + 19 * k]) for k in range(4)]
        records.setdefault(prn, []).append((toc, v))
        i += 8
    return records, alpha, beta


def satellite(v, toc, t):
    """ECEF position at GPS time t (seconds of week), clock (s), TGD (s)."""
    af0, af1, af2, _, crs, dn, m0, cuc, e, cus, sqrt_a, toe, cic, omega0, cis, i0, crc, w, omega_dot, idot = v[:20]
    a = sqrt_a ** 2
    tk = t - toe
    m = m0 + (math.sqrt(MU / a ** 3) + dn) * tk
    ecc = m
    for _ in range(30):
        ecc = m + e * math.sin(ecc)
    nu = math.atan2(math.sqrt(1 - e * e) * math.sin(ecc), math.cos(ecc) - e)
    phi = nu + w
    u = phi + cus * math.sin(2 * phi) + cuc * math.cos(2 * phi)
    r = a * (1 - e * math.cos(ecc)) + crs * math.sin(2 * phi) + crc * math.cos(2 * phi)
    inc = i0 + idot * tk + cis * math.sin(2 * phi) + cic * math.cos(2 * phi)
    om = omega0 + (omega_dot - OMEGA_E) * tk - OMEGA_E * toe
    x, y = r * math.cos(u), r * math.sin(u)
    pos = (x * math.cos(om) - y * math.cos(inc) * math.sin(om), x * math.sin(om) + y * math.cos(inc) * math.cos(om),
           y * math.sin(inc))
    dt = t - toc
    clock = af0 + af1 * dt + af2 * dt * dt + F_REL * e * sqrt_a * math.sin(ecc)
    return pos, clock, v[25]


def read_obs(path):
    """[(seconds of week, {prn: {type: value}})], GPS only, flags 0/1."""
    lines = open(path).read().splitlines()
    i, types = 0, []
    while "END OF HEADER" not in lines[i]:
        if "# / TYPES OF OBSERV" in lines[i]:
            types += lines[i][6:60].split()
        i += 1
    i += 1
    epochs = []
    per_line = 5
    while i < len(lines):
        head = lines[i]
        if not head.strip():
            i += 1
            continue
        flag, count = int(head[28]), int(head[29:32])
        if flag > 1:  # event: `count` special records follow
            i += 1 + count
            continue
        y, mo, d, h, mi = (int(head[3 * k:3 * k + 3]) for k in range(5))
        sow, _ = seconds_of_week(2000 + y if y < 80 else 1900 + y, mo, d, h, mi, number(head[15:26]))
        names, field = [], head[32:68]
        while len(names) < count:
            if len(names) and len(names) % 12 == 0:
                i += 1
                field = lines[i][32:68]
            k = len(names) % 12
            names.append(field[3 * k:3 * k + 3])
        i += 1
        rows_per_sat = (len(types) + per_line - 1) // per_line
        observations = {}
        for name in names:
            values = []
            for j in range(rows_per_sat):
                text = lines[i + j].ljust(80)
                for q in range(per_line):
                    f = text[16 * q:16 * q + 14]
                    values.append(number(f) if f.strip() else None)
            i += rows_per_sat
            if name[0] in "G ":
                observations[int(name[1:])] = dict(zip(types, values))
        epochs.append((sow, observations))
    return epochs


def geodetic(p):
    a, f = 6378137.0, 1 / 298.257223563
    e2 = f * (2 - f)
    lon = math.atan2(p[1], p[0])
    rho = math.hypot(p[0], p[1])
    lat, h = math.atan2(p[2], rho * (1 - e2)), 0.0
    for _ in range(10):
        n = a / math.sqrt(1 - e2 * math.sin(lat) ** 2)
        h = rho / math.cos(lat) - n
        lat = math.atan2(p[2], rho * (1 - e2 * n / (n + h)))
    return lat, lon, h


def look(receiver, sat):
    lat, lon, _ = geodetic(receiver)
    d = [sat[k] - receiver[k] for k in range(3)]
    e = -math.sin(lon) * d[0] + math.cos(lon) * d[1]
    n = -math.sin(lat) * math.cos(lon) * d[0] - math.sin(lat) * math.sin(lon) * d[1] + math.cos(lat) * d[2]
    u = math.cos(lat) * math.cos(lon) * d[0] + math.cos(lat) * math.sin(lon) * d[1] + math.sin(lat) * d[2]
    return math.atan2(u, math.hypot(e, n)), math.atan2(e, n)


def klobuchar(alpha, beta, lat, lon, az, el, t):
    """L1 slant delay, m (IS-GPS-200 20.3.3.5.2.5)."""
    e = el / math.pi
    psi = 0.0137 / (e + 0.11) - 0.022
    phi = max(-0.416, min(0.416, lat / math.pi + psi * math.cos(az)))
    lam = lon / math.pi + psi * math.sin(az) / math.cos(phi * math.pi)
    phi_m = phi + 0.064 * math.cos((lam - 1.617) * math.pi)
    local = (43200 * lam + t) % 86400
    amp = max(0.0, sum(alpha[k] * phi_m ** k for k in range(4)))
    per = max(72000.0, sum(beta[k] * phi_m ** k for k in range(4)))
    x = 2 * math.pi * (local - 50400) / per
    slant = 1 + 16 * (0.53 - e) ** 3
    return C * slant * (5e-9 + (amp * (1 - x * x / 2 + x ** 4 / 24) if abs(x) < 1.57 else 0.0))


def saastamoinen(lat, h, el):
    hgt = max(h, 0.0)
    p = 1013.25 * (1 - 2.2557e-5 * hgt) ** 5.2568
    temp = 15 - 6.5e-3 * hgt + 273.16
    e = 6.108 * 0.7 * math.exp((17.15 * temp - 4684) / (temp - 38.45))
    z = math.pi / 2 - el
    return 0.002277 / math.cos(z) * (p + (1255 / temp + 0.05) * e - 1.155 * math.tan(z) ** 2) / (
        1 - 0.00266 * math.cos(2 * lat) - 0.00028 * h / 1e3)


def residuals(obs_path, nav_path, truth, kind, mask_deg=10.0):
    """[(t, [(prn, el, az, residual)])]: observed minus modelled at the truth
    (IF-phase: the phase's, with the code's minus it as a fifth entry)."""
    records, alpha, beta = read_nav(nav_path)
    lat, lon, h = geodetic(truth)
    l1, l2 = C / F1, C / F2
    out = []
    for t, observations in read_obs(obs_path):
        rows = []
        for prn, o in observations.items():
            if prn not in records or o.get("C1") is None:
                continue
            if kind != "C1" and o.get("P2") is None:
                continue
            if kind == "IF-phase" and (o.get("L1") is None or o.get("L2") is None):
                continue
            toc, v = min(records[prn], key=lambda r: abs(r[1][11] - t))
            code = {"C1": o["C1"], "P2": o.get("P2")}.get(kind)
            if code is None:
                code = (GAMMA * o["C1"] - o["P2"]) / (GAMMA - 1)
            tx = t - code / C
            for _ in range(3):
                pos, clock, tgd = satellite(v, toc, tx)
                tx = t - code / C - clock
            pos, clock, tgd = satellite(v, toc, tx)
            rng = math.dist(pos, truth)
            for _ in range(3):  # the Earth's rotation during the flight
                th = OMEGA_E * rng / C
                rot = (pos[0] * math.cos(th) + pos[1] * math.sin(th), -pos[0] * math.sin(th) + pos[1] * math.cos(th),
                       pos[2])
                rng = math.dist(rot, truth)
            el, az = look(truth, rot)
            if el < math.radians(mask_deg):
                continue
            modelled = rng + saastamoinen(lat, h, el) - C * clock
            iono = klobuchar(alpha, beta, lat, lon, az, el, t)
            if kind == "C1":
                modelled += iono + C * tgd
            elif kind == "P2":
                modelled += GAMMA * (iono + C * tgd)
            if kind == "IF-phase":
                phase = (GAMMA * l1 * o["L1"] - l2 * o["L2"]) / (GAMMA - 1)
                rows.append((prn, el, az, phase - modelled, code - phase))
            else:
                rows.append((prn, el, az, code - modelled))
        out.append((t, rows))
    return out


def solve(a, b):
    """Least squares by the normal equations (Gauss-Jordan with pivoting)."""
    n = len(a[0])
    m = [[sum(r[i] * r[j] for r in a) for j in range(n)] + [sum(r[i] * y for r, y in zip(a, b))] for i in range(n)]
    for i in range(n):
        p = max(range(i, n), key=lambda r: abs(m[r][i]))
        m[i], m[p] = m[p], m[i]
        for r in range(n):
            if r != i and m[r][i] != 0:
                f = m[r][i] / m[i][i]
                m[r] = [x - f * y for x, y in zip(m[r], m[i])]
    return [m[i][n] / m[i][i] for i in range(n)]


def line_of_sight(el, az):
    # the range falls by this · (dE, dN, dU) when the receiver moves by it
    return [-math.cos(el) * math.sin(az), -math.cos(el) * math.cos(az), -math.sin(el)]


def epoch_solutions(data, offsets=None):
    """Median ENU error of the per-epoch fixes (position and clock)."""
    errors = []
    for _, rows in data:
        if len(rows) < 5:
            continue
        a = [line_of_sight(el, az) + [1.0] for _, el, az, _ in rows]
        b = [r - (offsets or {}).get(prn, 0.0) for prn, _, _, r in rows]
        errors.append(solve(a, b)[:3])
    return [statistics.median(e[k] for e in errors) for k in range(3)]


def satellite_means(data):
    per = {}
    for _, rows in data:
        mean = statistics.fmean(r for *_, r in rows)
        for prn, _, _, r in rows:
            per.setdefault(prn, []).append(r - mean)
    return {prn: statistics.fmean(v) for prn, v in per.items() if len(v) >= 60}


def phase_float(data):
    """ENU error of one position from the carrier over the file: a clock per
    epoch and a constant per satellite arc (new arc at a gap or a jump of
    the code minus the phase: a cycle slip)."""
    arc_of, last, arcs, rows_out = {}, {}, 0, []
    for k, (t, rows) in enumerate(data):
        for prn, el, az, r, code_minus_phase in rows:
            if prn not in last or t - last[prn][0] > 61 or abs(code_minus_phase - last[prn][1]) > 5:
                arc_of[prn], arcs = arcs, arcs + 1
            last[prn] = (t, code_minus_phase)
            rows_out.append((k, arc_of[prn], el, az, r))
    epochs = len(data)
    a, b = [], []
    for k, arc, el, az, r in rows_out:
        row = line_of_sight(el, az) + [0.0] * (epochs + arcs - 1)
        row[3 + k] = 1.0
        if arc > 0:  # the first arc's constant is in the clocks
            row[3 + epochs + arc - 1] = 1.0
        a.append(row)
        b.append(r)
    used = [c for c in range(len(a[0])) if any(row[c] for row in a)]
    return solve([[row[c] for c in used] for row in a], b)[:3]


def main(argv):
    if len(argv) not in (6, 11):
        sys.exit(__doc__)
    stations = [(argv[1 + 5 * s], argv[2 + 5 * s], tuple(float(x) for x in argv[3 + 5 * s:6 + 5 * s]))
                for s in range((len(argv) - 1) // 5)]
    means = []
    for obs, nav, truth in stations:
        print(obs)
        for kind in ("C1", "P2", "IF"):
            data = residuals(obs, nav, truth, kind)
            sat = satellite_means(data)
            e = epoch_solutions(data)
            f = epoch_solutions(data, sat)
            print(f"  {kind:8s} code, per epoch: E {e[0]:+.2f} N {e[1]:+.2f} U {e[2]:+.2f} m;"
                  f" satellite means removed: E {f[0]:+.2f} N {f[1]:+.2f} U {f[2]:+.2f} m")
            if kind == "IF":
                means.append(sat)
        p = phase_float(residuals(obs, nav, truth, "IF-phase"))
        print(f"  IF phase float over the file: E {p[0]:+.2f} N {p[1]:+.2f} U {p[2]:+.2f} m")
    if len(means) == 2:
        common = sorted(set(means[0]) & set(means[1]))
        print("IF code residual per satellite (epoch mean removed), station 1 / station 2, m:")
        print("  " + "  ".join(f"G{p:02d} {means[0][p]:+.2f}/{means[1][p]:+.2f}" for p in common))


if __name__ == "__main__":
    main(sys.argv)
