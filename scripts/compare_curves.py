#!/usr/bin/env python3
"""Compares two monotonic runs of cemdem (their summary.json and curve.csv): strength,
modulus and strain at peak, and the RMS of the load difference up to the reference peak as
a fraction of the reference peak load (the test curve interpolated at the reference's
deflections on its rising branch).

    python3 scripts/compare_curves.py <reference run folder> <test run folder>
"""
import csv
import json
import sys


def curve(folder):
    with open(f"{folder}/curve.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    return [float(r["deflection_mm"]) for r in rows], [float(r["load_n"]) for r in rows]


def rising(d, p):
    """The points up to the peak load."""
    k = max(range(len(p)), key=p.__getitem__)
    return d[: k + 1], p[: k + 1]


def at(d, p, x):
    """The load at deflection x on the branch (d, p), by linear interpolation."""
    for k in range(1, len(d)):
        if d[k] >= x:
            span = d[k] - d[k - 1]
            t = (x - d[k - 1]) / span if span > 0 else 0.0
            return p[k - 1] + t * (p[k] - p[k - 1])
    return p[-1]


def main(ref, test):
    a, b = (json.load(open(f"{x}/summary.json")) for x in (ref, test))
    dr, pr = rising(*curve(ref))
    dt, pt = rising(*curve(test))
    peak = max(pr)
    diffs = [at(dt, pt, x) - y for x, y in zip(dr, pr) if x <= dt[-1]]
    rms = (sum(e * e for e in diffs) / len(diffs)) ** 0.5 / peak if diffs else float("nan")
    for key in ("flexural_strength_mpa", "flexural_modulus_mpa", "strain_at_peak"):
        print(f"{key}: {a[key]:.6g} {b[key]:.6g} ({100 * (b[key] / a[key] - 1):+.2f} %)")
    print(f"curve RMS up to the peak / peak: {100 * rms:.2f} %  ({len(diffs)} points)")
    print(f"wall_s: {a['wall_s']:.1f} {b['wall_s']:.1f}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
