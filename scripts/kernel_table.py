#!/usr/bin/env python3
"""The kernel table of docs/kernels.md: `auto` against every fixed kernel,
filtered 2D/3D median and mean at a 10 s lag, one row per drive, problem,
fault level and seed, through `fixlag sweep`. Each row marks auto's gap to
the best fixed kernel of the row (median 2D and 3D).

    scripts/kernel_table.py --fixlag build/apps/fixlag --out results/table \
        --drive berlin=data/Berlin_Potsdamer_Platz_Input.txt:gnss-cv,gnss-odo:0,0.2,0.3,0.49:1,2 \
        --drive open-sky=../shared/data/sim/open-sky_s1_consumer_Input.txt:gnss-cv:0:1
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
    ap.add_argument("--fixlag", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--drive", action="append", required=True, help="NAME=FILE:PROBLEMS:LEVELS:SEEDS")
    ap.add_argument("--auto", default="auto", help="spec of the adaptive kernel")
    ap.add_argument("--json", help="write the rows here too")
    a = ap.parse_args()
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
                j = sweep(a.fixlag, data, problem, lv, seed, FIXED + [a.auto], out, [])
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
                    rows.append(row)
                    print_row(row, a.auto)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)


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
