#!/usr/bin/env bash
# Is the Paris C–m ridge physics or a calibration defect?
#
# Runs the twin material of data/lab/twin_small (E0 2 GPa, σt0 = C0 = 90 kPa, u_c 0.03 mm)
# with three Paris pairs on packings 201 and 203 at stress ratios 0.80, 0.85, 0.90 and 0.95:
#   truth    C 1e-11,   m 1.3
#   steep    C 1.9e-12, m 1.52  (the two-packing diagnostic's infill point, misfit 0.16)
#   shallow  C 4.5e-11, m 1.1   (same rate C·ΔK^m as the truth at ΔK ≈ 1.9 kPa·√m)
# and tabulates the lives side by side (same packings: no packing scatter between columns).
# 24 cyclic runs, about 35 min on 2 cores. A folder that already has its sn.csv is not rerun.
#
#   bash benches/paris_ridge.sh [out-dir]     (default reports/identifiability/paris_ridge)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-reports/identifiability/paris_ridge}
bin=${CEMDEM:-target/release/cemdem}
[ -x "$bin" ] || cargo build --release
material=contact_modulus_gpa=2.0,tensile_strength_kpa=90,cohesion_kpa=90,softening_normal_mm=0.03,softening_shear_mm=0.03

run() {
    local name=$1 paris=$2
    mkdir -p "$out/$name"
    if [ ! -f "$out/$name/sn.csv" ]; then
        "$bin" twin data/scenes/small_cyclic.toml --seeds 201,203 \
            --stress-ratios 0.8,0.85,0.9,0.95 --out "$out/$name" --set "$material,$paris"
    fi
}
run truth paris_c=1e-11,paris_m=1.3
run steep paris_c=1.9e-12,paris_m=1.52
run shallow paris_c=4.5e-11,paris_m=1.1

# lives.csv: one row per (stress ratio, packing); runouts marked with a trailing "+".
awk -F, '
    FNR == 1 { col++ }
    /^#/ || /^stress_ratio/ { next }
    { k = $1 "," $4; if (!(k in seen)) { seen[k] = 1; keys[++n] = k }
      life[col, k] = $2 ($3 == 1 ? "+" : "") }
    END {
        print "stress_ratio,packing,truth_m1.3,steep_m1.52,shallow_m1.1"
        for (i = 1; i <= n; i++) { k = keys[i]; print k "," life[1, k] "," life[2, k] "," life[3, k] }
    }' "$out/truth/sn.csv" "$out/steep/sn.csv" "$out/shallow/sn.csv" > "$out/lives.csv"
cat "$out/lives.csv"
