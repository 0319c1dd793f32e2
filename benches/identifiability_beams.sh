#!/usr/bin/env bash
# How many lab beams of which size pin the stage-1 parameters? Twin data at parameters the
# campaign is not told (E0 3.1 GPa, σt0 125 kPa, C0 160 kPa, u_c 0.022 mm), 2 % noise on every
# stress value, packing seeds 401–412; campaigns on the first 3, 6 and 12 beams, as a new user
# would write them: E0, σt0 and C0 without bounds (derived from the data), u_c 0.002–0.1 mm,
# the shipped stage-1 settings (3 packings per point, 10 design points per searched
# parameter, 10 infill points, 4 confirmation packings, screening preset).
#
#   bash benches/identifiability_beams.sh [out-dir] [scene ...]
#       (default reports/identifiability/beams, data/scenes/small_monotonic.toml)
#   CEMDEM=target/debug/cemdem BEAMS="3 6" bash benches/identifiability_beams.sh /tmp/ib
#   SPECIMENS=12 BEAMS=12 bash benches/identifiability_beams.sh   (12 packings per point)
#   BEAMS=3 bash benches/identifiability_beams.sh reports/identifiability/beams \
#       data/scenes/four_point_monotonic.toml                     (the full-size beam)
#
# Each campaign writes its calibration folder; the table (relative sd and error of each
# parameter against the number of beams) goes to <out-dir>/table.md.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-reports/identifiability/beams}
shift || true
scenes=("$@")
[ ${#scenes[@]} -gt 0 ] || scenes=(data/scenes/small_monotonic.toml)
bin=${CEMDEM:-target/release/cemdem}
[ -x "$bin" ] || cargo build --release
beams=${BEAMS:-3 6 12}
specimens=${SPECIMENS:-3}
suffix=""
[ "$specimens" = 3 ] || suffix="_p$specimens"
truth="contact_modulus_gpa=3.1,cohesion_kpa=160,tensile_strength_kpa=125,softening_normal_mm=0.022,softening_shear_mm=0.022"
root=$(pwd)
mkdir -p "$out"
for scene in "${scenes[@]}"; do
    name=$(basename "$scene" .toml)
    data="$out/$name/data"
    # Only the beams the rows need (each beam's data depend on its own seed alone).
    most=0
    for n in $beams; do [ "$n" -gt "$most" ] && most=$n; done
    missing=$(for s in $(seq 401 $((400 + most))); do [ -f "$data/beam_$s.csv" ] || printf '%s,' "$s"; done)
    if [ -n "$missing" ]; then
        "$bin" twin "$scene" --seeds "${missing%,}" \
            --out "$data" --set "$truth" --noise 0.02 >>"$out/$name.twin.log" 2>&1
    fi
    for n in $beams; do
        dir="$out/$name/beams_$n$suffix"
        [ -f "$dir/summary.json" ] && continue
        mkdir -p "$out/$name"
        curves=$(for s in $(seq 401 $((400 + n))); do printf '"%s/%s/beam_%s.csv", ' "$root" "$data" "$s"; done)
        cat >"$out/$name/beams_$n$suffix.toml" <<TOML
name = "beams_$n"
seed = 2026
fidelity = "screening"

[monotonic]
scene = "$root/$scene"
curves = [${curves%, }]
specimens = $specimens
infill_points = 10
confirm_specimens = 4

[[monotonic.parameters]]
name = "contact_modulus_gpa"
truth = 3.1

[[monotonic.parameters]]
name = "tensile_strength_kpa"
truth = 125.0

[[monotonic.parameters]]
name = "cohesion_kpa"
truth = 160.0

[[monotonic.parameters]]
name = "softening_normal_mm"
also = ["softening_shear_mm"]
lower = 0.002
upper = 0.1
scale = "log"
truth = 0.022
TOML
        "$bin" calibrate "$out/$name/beams_$n$suffix.toml" --out "$dir" >"$dir.log" 2>&1 \
            || { echo "failed: $dir (see $dir.log)" >&2; continue; }
        rm -f "$dir/evaluations.jsonl"
    done
done
python3 - "$out" <<'PY'
import glob, json, os, sys
out = sys.argv[1]
rows = ["| specimen | beams | packings per point | DEM runs | misfit fresh / expected | E0 | σt0 | C0 | u_c |",
        "|---|---|---|---|---|---|---|---|---|"]
def key(p):
    parts = p.split('/')[-2].split('_')
    return (p.split('/')[-3], int(parts[1]), parts[2] if len(parts) > 2 else "")
for f in sorted(glob.glob(f"{out}/*/beams_*/summary.json"), key=key):
    parts = f.split('/')[-2].split('_')
    beams = parts[1]
    packings = parts[2][1:] if len(parts) > 2 else "3"
    s = json.load(open(f)); m = s["monotonic"]
    cells = []
    for p in m["parameters"]:
        e = p["relative_error"]; r = p["relative_sd"]
        tag = "on bound" if p.get("on_bound") else ("id." if p["identifiable"] else "")
        cells.append(f"{100*e:+.0f} % (sd {r:.2f}{', ' + tag if tag else ''})")
    exp = m["expected_misfit"] or float("nan")
    rows.append(f"| {f.split('/')[-3]} | {beams} | {packings} | {s['dem_evaluations']} | "
                f"{m['misfit_fresh_packings']:.3f} / {exp:.3f} | " + " | ".join(cells) + " |")
text = "\n".join(rows) + "\n"
open(os.path.join(out, "table.md"), "w").write(text)
print(text)
PY
