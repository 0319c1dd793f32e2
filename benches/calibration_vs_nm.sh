#!/usr/bin/env bash
# Calibration benchmark over several calibration seeds: DEM runs until the stage-1 misfit first
# reaches the target (5 %), for the surrogate search and for argmin's Nelder–Mead run directly
# on the DEM (three starts each), with the same data, packings, fidelity and specimens.
#
#   benches/calibration_vs_nm.sh [campaign] [seeds] [nm_budget_points] [out_dir]
#
# Defaults: calibrations/twin_small_monotonic_lhs8.toml, seeds 2026..2030, a Nelder–Mead
# budget of 51 parameter points per start, reports/calibration/benchmark_seeds. Run from the
# repository root. Each seed writes a campaign copy with that `seed` (it sets the calibration
# packings, the design and the Nelder–Mead random starts) and runs
# `cemdem calibrate <copy> --out <dir>/seed_<s> --direct-nelder-mead --direct-budget <b>`.
# The table goes to stdout and to <dir>/runs_to_target.csv. About 1–2 min per seed on 2 cores.
# Each seed's folder keeps summary.json, direct_nelder_mead.json and calibrated.toml; the run
# database and the figures are deleted unless KEEP_ALL=1. REPORT_ONLY=1 skips the runs and
# rebuilds the table from the seed folders already there.
#
# Statistics. A Nelder-Mead start that could not reach the target within its budget counts
# as "more than the DEM runs it made". A start whose every point was infeasible (no DEM run:
# the simplex had nothing to follow) is left out: it measures nothing. A seed's Nelder-Mead
# value is the median over its remaining starts (the mean of the middle two for an even
# count); a median that involves a start that did not reach the target is a lower bound,
# written ">N". Ratios follow the same rule.
set -euo pipefail
campaign="${1:-calibrations/twin_small_monotonic_lhs8.toml}"
seeds="${2:-2026,2027,2028,2029,2030}"
budget="${3:-51}"
out="${4:-reports/calibration/benchmark_seeds}"
[ -f "$campaign" ] || { echo "campaign $campaign not found (run from the repository root)" >&2; exit 2; }
grep -q '^seed *= *[0-9]*' "$campaign" || { echo "$campaign has no top-level 'seed = N' line" >&2; exit 2; }
[ "${REPORT_ONLY:-0}" = 1 ] || cargo build --release --quiet
mkdir -p "$out"
dir="$(dirname "$campaign")"
csv="$out/runs_to_target.csv"
echo "seed,surrogate_runs_to_target,nm_centre,nm_random_1,nm_random_2,nm_median,ratio_nm_median_to_surrogate,surrogate_misfit,surrogate_misfit_fresh" > "$csv"
copy=""
# The campaign copy is removed however the script ends (a failed seed, Ctrl-C).
trap 'rm -f "$copy"' EXIT
for s in ${seeds//,/ }; do
  if [ "${REPORT_ONLY:-0}" != 1 ]; then
    # The copy sits beside the original so its relative data paths still resolve.
    copy="$dir/.bench_seed_$s.toml"
    sed "s/^seed *= *[0-9]*/seed = $s/" "$campaign" > "$copy"
    target/release/cemdem calibrate "$copy" --out "$out/seed_$s" --fresh --direct-nelder-mead \
      --direct-budget "$budget" > "$out/seed_$s.log" 2>&1 || { echo "seed $s failed: see $out/seed_$s.log" >&2; exit 1; }
    rm -f "$copy"
    if [ "${KEEP_ALL:-0}" != 1 ]; then
      (cd "$out/seed_$s" && rm -f evaluations.jsonl* ./*.svg index.html grading.csv)
    fi
  fi
  python3 - "$out/seed_$s" "$s" >> "$csv" <<'PY'
import json, sys
d, s = sys.argv[1], sys.argv[2]
nm = json.load(open(d + "/direct_nelder_mead.json"))
m = json.load(open(d + "/summary.json"))["monotonic"]
sur = nm["surrogate_dem_runs_to_target"]

def start_value(st):
    """(runs, exact) for a start; None if it made no DEM run (infeasible)."""
    if st["dem_runs"] == 0:
        return None
    if st["dem_runs_to_target"] is not None:
        return (st["dem_runs_to_target"], True)
    return (st["dem_runs"], False)  # more than this

def median(vals):
    vals = sorted(vals, key=lambda v: (v[0], not v[1]))
    k = len(vals)
    mid = vals[k // 2 - 1: k // 2 + 1] if k % 2 == 0 else [vals[k // 2]]
    return (sum(v[0] for v in mid) / len(mid), all(v[1] for v in mid))

def show(v):
    if v is None:
        return "infeasible"
    return f"{v[0]:g}" if v[1] else f">{v[0]:g}"

starts = [start_value(st) for st in nm["starts"]]
feasible = [v for v in starts if v is not None]
med = median(feasible) if feasible else None
ratio = "" if (sur is None or med is None) else (("" if med[1] else ">") + f"{med[0] / sur:.2f}")
print(",".join([s, "" if sur is None else str(sur)] + [show(v) for v in (starts + [None] * 3)[:3]] +
               ["" if med is None else show(med), ratio,
                f"{m['misfit_calibration_packings']:.4f}", f"{m['misfit_fresh_packings']:.4f}"]))
PY
  tail -n 1 "$csv"
done
python3 - "$csv" "$budget" <<'PY'
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1])))
def val(v):
    """(value, exact): '>N' is a lower bound."""
    return (float(v[1:]), False) if v.startswith(">") else (float(v), True)
def median(vals):
    vals = sorted(vals, key=lambda v: (v[0], not v[1]))
    k = len(vals)
    mid = vals[k // 2 - 1: k // 2 + 1] if k % 2 == 0 else [vals[k // 2]]
    m = sum(v[0] for v in mid) / len(mid)
    return f"{m:.3g}" if all(v[1] for v in mid) else f">{m:.3g}"
sur = [val(r["surrogate_runs_to_target"]) for r in rows]
nm = [val(r["nm_median"]) for r in rows]
ratios = [val(r["ratio_nm_median_to_surrogate"]) for r in rows]
print(f"{len(rows)} seeds; Nelder-Mead budget {sys.argv[2]} points per start ('>N': not reached within it)")
print(f"median DEM runs to the target: surrogate {median(sur)}, Nelder-Mead (median start) {median(nm)}")
ms, mn = median(sur), median(nm)
ratio = (">" if mn.startswith(">") else "") + f"{float(mn.lstrip('>')) / float(ms.lstrip('>')):.2f}"
print(f"ratio of the medians {ratio}; median of the per-seed ratios {median(ratios)}")
PY
