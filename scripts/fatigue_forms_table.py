#!/usr/bin/env python3
"""Tabulates a fatigue-form study (benches/fatigue_forms.sh): one row per variant and packing
from each run's summary.json, the seed's behaviours as cemdem measured them.

    python3 scripts/fatigue_forms_table.py <study-dir> [--csv]
"""
import json, os, sys


def final_ratio(run_dir):
    """Modulus ratio of the last solved cycle before the end (the lowest before a collapse)."""
    path = os.path.join(run_dir, "degradation.csv")
    if not os.path.isfile(path):
        return "–"
    with open(path) as f:
        rows = [l.split(",") for l in f.read().split("\n")[1:] if l]
    return f"{float(rows[-1][2]):.2f}" if rows else "–"


def row(variant, seed, d, run_dir):
    b = d["behaviour"]
    st = b.get("stages")
    cracks = b.get("cracks", [])
    life = f'{d["cycles_to_failure"]:.0f}' + ("+" if d["runout"] else "")
    if st:
        bounds = f'{st["boundaries"][0]:.2f} / {st["boundaries"][1]:.2f}'
        slopes = " / ".join(f"{s:.2f}" for s in st["slopes"])
        stages = "yes" if st["three_stages"] else (
            "no stage 3" if not st["unstable_final_stage"] else "no fast stage 1")
        if d["runout"]:
            stages += " (runout: curve to the shake-down)"
    else:
        bounds, slopes, stages = "–", "–", "–"
    picture = " → ".join(
        f'{c["cracked"]}/{c["broken"]}' + (" M" if c["macro_crack"] else "") for c in cracks)
    height = f'{cracks[-1]["crack_height"]:.2f}' if cracks else "–"
    rec = b.get("recoverable")
    if rec:
        share = rec.get("permanent_share")
        recov = f'{rec["range_modulus_ratio"]:.2f}'
        share = "–" if share is None else f"{share:.2f}"
    else:
        recov, share = "–", "–"
    return [variant, str(seed), life, d["failure_mode"], final_ratio(run_dir), recov, share, bounds, slopes,
            stages, picture, height, "yes" if b["diffuse_then_macro_crack"] else "no", str(d["explicit_cycles"]),
            f'{d["wall_s"]:.0f}']


def main():
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    root = sys.argv[1]
    rows = []
    for variant in sorted(os.listdir(root)):
        vdir = os.path.join(root, variant)
        if not os.path.isdir(vdir):
            continue
        for run in sorted(os.listdir(vdir)):
            path = os.path.join(vdir, run, "summary.json")
            if run.startswith("seed") and os.path.isfile(path):
                with open(path) as f:
                    rows.append(row(variant, run[4:], json.load(f), os.path.join(vdir, run)))
    head = ["variant", "packing", "N_f", "end", "E/E₀ at the end", "E_r/E_r0 at the end", "permanent share",
            "stage ends (N/N_f)", "stage slopes", "three stages", "cracked/broken at stage ends (M = macro-crack)",
            "crack height / depth", "diffuse, then macro-crack", "solved cycles", "wall (s)"]
    if "--csv" in sys.argv:
        print(",".join(head))
        for r in rows:
            print(",".join(c.replace(",", ";") for c in r))
        return
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for r in rows:
        print("| " + " | ".join(r) + " |")


if __name__ == "__main__":
    main()
