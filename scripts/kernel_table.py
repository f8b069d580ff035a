#!/usr/bin/env python3
"""The kernel table of docs/kernels.md: `auto` against every fixed kernel,
filtered 2D/3D median and mean at a 10 s lag, one row per drive, problem,
fault level and seed, through `fixlag sweep`. Each row marks auto's gap to
the best fixed kernel of the row (median 2D and 3D).

    scripts/kernel_table.py --fixlag build/apps/fixlag --out results/table \
        --drive berlin=data/Berlin_Potsdamer_Platz_Input.txt:gnss-cv,gnss-odo:0,0.2,0.3,0.49:1,2 \
        --drive open-sky=../shared/data/sim/open-sky_s1_consumer_Input.txt:gnss-cv:0:1

With --sweep-args the sweep options go to every kernel's runs (`auto` has
no hand-set rule on either way).
"""
import argparse, json, os, subprocess, sys

FIXED = ["l2", "huber", "cauchy", "dcs", "tukey", "geman-mcclure", "welsch", "skew", "switch", "maxmix", "adaptive"]


def sweep(fixlag, data, problem, levels, seed, kernels, out, extra):
    os.makedirs(out, exist_ok=True)
    cmd = [fixlag, "sweep", "--data", data, "--problem", problem, "--lag", "10", "--kernels", ",".join(kernels),
           "--faults", levels, "--seeds", str(seed), "--jobs", "2", "--out", out, "--json"] + extra
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit("sweep failed: " + " ".join(cmd) + "\n" + r.stderr)
    return json.loads(r.stdout)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--fixlag")
    ap.add_argument("--out")
    ap.add_argument("--drive", action="append", help="NAME=FILE:PROBLEMS:LEVELS:SEEDS")
    ap.add_argument("--render", help="no runs: write --markdown from this rows JSON (of --json)")
    ap.add_argument("--auto", default="auto", help="spec of the adaptive kernel")
    ap.add_argument("--json", help="write the rows here too")
    ap.add_argument("--markdown", help="write docs/kernels.md's median and mean tables here")
    ap.add_argument("--fixed-from", help="run only the --auto kernel; the fixed kernels' figures are this rows "
                                         "JSON's (of an earlier --json with the same drives)")
    ap.add_argument("--sweep-args", default="",
                    help="more fixlag sweep options for every kernel, e.g. '--start-window 0 --lock-in-guard off "
                         "--skew-adaptation off' (the fixed kernels without the hand-set rules)")
    a = ap.parse_args()
    if a.render:
        with open(a.render) as f:
            rows = json.load(f)
        with open(a.markdown or "/dev/stdout", "w") as f:
            for stat, title in (("med", "medians"), ("mean", "means")):
                f.write(markdown_table(rows, a.auto, stat, title) + "\n\n")
        return
    if not (a.fixlag and a.out and a.drive):
        ap.error("--fixlag, --out and --drive are needed (or --render)")
    fixed_rows = {}
    if a.fixed_from:
        with open(a.fixed_from) as f:
            for r in json.load(f):
                fixed_rows[label(r)] = {k: v for k, v in r["kernels"].items() if k in FIXED}
    rows = []
    for d in a.drive:
        name, rest = d.split("=", 1)
        data, problems, levels, seeds = rest.rsplit(":", 3)
        for problem in problems.split(","):
            for seed in seeds.split(","):
                out = os.path.join(a.out, f"{name}_{problem}_s{seed}")
                lv = levels
                if seed != seeds.split(",")[0]:  # the clean drive does not depend on the fault seed
                    lv = ",".join(x for x in levels.split(",") if float(x) != 0)
                if not lv:
                    continue
                kernels = [a.auto] if a.fixed_from else FIXED + [a.auto]
                j = sweep(a.fixlag, data, problem, lv, seed, kernels, out, a.sweep_args.split())
                by = {}
                for c in j["cells"]:
                    by.setdefault(c["fault_level"], {})[c["kernel"]] = c
                for level, cells in sorted(by.items()):
                    row = {"drive": name, "problem": problem, "level": level, "seed": int(seed) if level else None,
                           "kernels": {}}
                    for k, c in cells.items():
                        e2, e3 = c.get("errors_2d"), c.get("errors_3d")
                        row["kernels"][k] = None if not e2 else {
                            "med2": e2["median"], "mean2": e2["mean"], "med3": e3["median"], "mean3": e3["mean"]}
                    if a.fixed_from:
                        if label(row) not in fixed_rows:
                            sys.exit(f"--fixed-from has no row {label(row)}")
                        row["kernels"].update(fixed_rows[label(row)])
                    rows.append(row)
                    print_row(row, a.auto)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)
    if a.markdown:
        with open(a.markdown, "w") as f:
            for stat, title in (("med", "medians"), ("mean", "means")):
                f.write(markdown_table(rows, a.auto, stat, title) + "\n\n")


def label(row):
    problem = {"gnss-cv": "cv", "gnss-odo": "odo", "gnss-imu": "imu"}.get(row["problem"], row["problem"])
    seed = "" if row["seed"] is None else f" s{row['seed']}"
    level = f"{row['level']:g}"
    return f"{row['drive']} {problem} f={level}{seed}"


def markdown_table(rows, auto, stat, title):
    """One table of the docs: every kernel's 2D/3D `stat` (med or mean), the best fixed kernel, auto's gap."""
    k2, k3 = stat + "2", stat + "3"
    out = [f"**{title}**, 2D/3D m (filtered, lag 10 s); *best fixed* in the last columns; "
           f"auto's gap to it on the 2D and the 3D {title[:-1]}", "",
           "| row | " + " | ".join(FIXED) + " | **auto** | best fixed 2D, 3D | auto gap 2D/3D | within 5 % |",
           "|---" * (len(FIXED) + 5) + "|"]
    met = 0
    for row in rows:
        ks = row["kernels"]
        fixed = {k: v for k, v in ks.items() if k != auto and v}
        au = ks.get(auto)
        if not fixed or not au:
            continue
        b2 = min(fixed.items(), key=lambda kv: kv[1][k2])
        b3 = min(fixed.items(), key=lambda kv: kv[1][k3])
        g2, g3 = au[k2] / b2[1][k2] - 1, au[k3] / b3[1][k3] - 1
        ok = g2 <= 0.05 and g3 <= 0.05
        met += ok
        cells = " | ".join(f"{ks[k][k2]:.2f}/{ks[k][k3]:.2f}" if ks.get(k) else "-" for k in FIXED)
        out.append(f"| {label(row)} | {cells} | **{au[k2]:.2f}/{au[k3]:.2f}** | {b2[0]} {b2[1][k2]:.2f}, "
                   f"{b3[0]} {b3[1][k3]:.2f} | {g2:+.0%}/{g3:+.0%} | {'yes' if ok else 'no'} |")
    out += ["", f"within 5 % on both: {met} of {len(out) - 4} rows"]
    return "\n".join(out)


def print_row(row, auto):
    ks = row["kernels"]
    fixed = {k: v for k, v in ks.items() if k != auto and v}
    au = ks.get(auto)
    best2 = min(fixed.items(), key=lambda kv: kv[1]["med2"])
    best3 = min(fixed.items(), key=lambda kv: kv[1]["med3"])
    cells = " | ".join(f"{ks[k]['med2']:.2f}/{ks[k]['med3']:.2f}" if ks.get(k) else "-" for k in FIXED)
    gap2 = au["med2"] / best2[1]["med2"] - 1 if au else float("nan")
    gap3 = au["med3"] / best3[1]["med3"] - 1 if au else float("nan")
    ok = "yes" if au and gap2 <= 0.05 and gap3 <= 0.05 else "no"
    seed = "" if row["seed"] is None else f" s{row['seed']}"
    print(f"| {row['drive']} {row['problem']} f={row['level']}{seed} | {cells} | "
          f"{au['med2']:.2f}/{au['med3']:.2f} ({au['mean2']:.2f}/{au['mean3']:.2f}) | "
          f"{best2[0]} {best2[1]['med2']:.2f}, {best3[0]} {best3[1]['med3']:.2f} | {gap2:+.0%}/{gap3:+.0%} {ok} |",
          flush=True)


if __name__ == "__main__":
    main()
