#!/usr/bin/env bash
# DEM runs to a 5 % stage-1 misfit with the default design (what a campaign that names no
# initial_points, design_specimens or stress_scale gets), over calibration seeds, on the
# shipped small twin problem (calibrations/twin_small_monotonic.toml without those keys) and
# on the real-scale twin (calibrations/twin_real_monotonic.toml). Each variant adds keys:
#   default   nothing
#   mixed     design_specimens = 1 (the design on one of the three calibration packings)
#
#   bash benches/default_design.sh [out-dir] [seeds]
#       (default reports/calibration/default_design, seeds 2026,2027,2028,2029,2030)
#   CEMDEM=target/debug/cemdem VARIANTS="mixed" bash benches/default_design.sh /tmp/dd 2026
#   GL_PYTHON=VENV/bin/python GL_SEEDS=0,1,2,3,4 bash benches/default_design.sh
#       also runs GrainLearning 2.0.5 (benches/gl_stage1.py; VENV: a virtual environment with
#       `pip install grainlearning==2.0.5`) on both problems, at each of GL_SEEDS; with
#       GL_LOG=1 it samples the log-scale parameters in ln (variant grainlearning_log)
#   GL_PROBLEMS=twin_real_monotonic GL_JOBS=1 …: that problem only, one point at a time
#
# Table: <out-dir>/runs_to_target.csv (campaign, variant, seed, DEM runs to the target, all
# DEM runs, misfit on calibration and fresh packings) and the medians on stdout.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-reports/calibration/default_design}
seeds=${2:-2026,2027,2028,2029,2030}
bin=${CEMDEM:-target/release/cemdem}
[ -x "$bin" ] || cargo build --release
variants=${VARIANTS-default mixed}   # VARIANTS="" runs none (GrainLearning only)
mkdir -p "$out"
copy=""
trap 'rm -f "$copy"' EXIT
for base in twin_small_monotonic twin_real_monotonic; do
  for v in $variants; do
    for s in ${seeds//,/ }; do
      dir="$out/$base/$v/seed_$s"
      [ -f "$dir/summary.json" ] && continue
      mkdir -p "$out/$base/$v"
      # The copy sits beside the original so its relative data paths still resolve.
      copy="calibrations/.default_design_${base}_${v}_$s.toml"
      sed -e "s/^seed *= *[0-9]*/seed = $s/" -e '/^initial_points/d' -e '/^design_specimens/d' \
          -e '/^stress_scale/d' "calibrations/$base.toml" > "$copy"
      if [ "$v" = mixed ]; then
        sed -i 's/^specimens = \(.*\)/specimens = \1\ndesign_specimens = 1/' "$copy"
      fi
      "$bin" calibrate "$copy" --out "$dir" --target 0.05 > "$dir.log" 2>&1 \
        || { echo "failed: $dir (see $dir.log)" >&2; rm -f "$copy"; continue; }
      rm -f "$copy" "$dir/evaluations.jsonl" "$dir"/*.svg "$dir/index.html" "$dir/grading.csv"
    done
  done
done
if [ -n "${GL_PYTHON:-}" ]; then
  gl=grainlearning
  gl_flags=()
  if [ -n "${GL_LOG:-}" ]; then gl=grainlearning_log; gl_flags=(--log); fi
  for base in ${GL_PROBLEMS:-twin_small_monotonic twin_real_monotonic}; do
    mkdir -p "$out/$base/$gl"
    gl_seeds=${GL_SEEDS:-0,1,2,3,4}
    for s in ${gl_seeds//,/ }; do
      res="$out/$base/$gl/seed_$s.json"
      [ -f "$res" ] && continue
      "$GL_PYTHON" benches/gl_stage1.py "calibrations/$base.toml" --seed "$s" --bin "$bin" \
        --jobs "${GL_JOBS:-2}" "${gl_flags[@]}" --out "$res" > "$out/$base/$gl/seed_$s.log" 2>&1 \
        || { echo "failed: GrainLearning $base seed $s" >&2; rm -f "$res"; }
    done
  done
fi
python3 - "$out" <<'PY'
import glob, json, os, statistics, sys
out = sys.argv[1]
rows = ["campaign,variant,seed,dem_runs_to_target,dem_runs,misfit_calibration,misfit_fresh"]
groups = {}
for f in sorted(glob.glob(f"{out}/*/*/seed_*/summary.json")):
    base, v, seed = f.split("/")[-4:-1]
    s = json.load(open(f)); m = s["monotonic"]
    t = m["dem_runs_to_target"]
    rows.append(f"{base},{v},{seed[5:]},{'' if t is None else t},{s['dem_evaluations']},"
                f"{m['misfit_calibration_packings']:.4f},{m['misfit_fresh_packings']:.4f}")
    groups.setdefault((base, v), []).append(t)
for f in sorted(glob.glob(f"{out}/*/grainlearning*/seed_*.json")):
    base, v = f.split("/")[-3:-1]
    r = json.loads(open(f).read())
    t = r["dem_runs_to_target"]
    rows.append(f"{base},{v},{r['seed']},{'' if t is None else t},{r['dem_runs']},"
                f"{r['best_misfit']:.4f},")
    groups.setdefault((base, v), []).append(t)
open(os.path.join(out, "runs_to_target.csv"), "w").write("\n".join(rows) + "\n")
for (base, v), ts in sorted(groups.items()):
    reached = [t for t in ts if t is not None]
    # A seed that never reached the target counts as more than any that did.
    vals = sorted(reached) + [float("inf")] * (len(ts) - len(reached))
    med = statistics.median(vals) if vals else float("nan")
    print(f"{base:22s} {v:8s} runs to 5 %: {ts}  median {med}")
PY
