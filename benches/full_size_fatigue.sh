#!/usr/bin/env bash
# Cost of full-size fatigue tests with the quasi-static load cycles (docs/quasi_static.md,
# "Full-size fatigue: the cost table"). One thread per run, two runs at a time.
#
#   bash benches/full_size_fatigue.sh [out-dir] [row ...]     (default /tmp/cemdem-full-fatigue)
#
# Rows (default: cycle shipped):
#   cycle     the full-size beam at SR 0.5, every cycle solved (jump_damage = 0), 100 cycles:
#             wall time per solved cycle, packing and seating included
#   shipped   four_point_cyclic.toml at SR 0.77 with P_ult given, packings 1–3: run to the verdict
#   snapping  the fatigue study's snapping case (damage_only, transition ΔK D_t 0.3, m 8,
#             C 4.7e-35, yielding cycles tire, u_c 0.005 mm), packings 1–3; each measures P_ult
#   reference the every-cycle reference at SR 0.90, packing 1, to 10⁴ cycles
# Each run's folder holds summary.json (wall_s, solved cycles, the quasi-static statistics);
# the script prints one CSV row per run and writes them to <out-dir>/bench.csv.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-/tmp/cemdem-full-fatigue}
shift || true
rows=("$@")
[ ${#rows[@]} -gt 0 ] || rows=(cycle shipped)
bin=${CEMDEM:-target/release/cemdem}
[ -x "$bin" ] || cargo build --release
jobs=${JOBS:-2}
mkdir -p "$out"
grading=$(pwd)/data/gradings/
# P_ult (N) of packings 1–3 at the scene's u_c (reports/four_point_cyclic*/summary.json).
declare -A PULT=([1]=61.318116453959256 [2]=27.31766985683662 [3]=42.16675334494762)

# scene <name> <seed> <sed expression ...>: a copy of the full-size scene with the edits.
scene() {
    local name=$1 seed=$2
    shift 2
    sed -e "s|\"../gradings/|\"$grading|" -e "s|^seed = 1|seed = $seed|" \
        -e "s|^\[numerics\]|[numerics]\nthreads = 1|" "$@" \
        data/scenes/four_point_cyclic.toml >"$out/$name.toml"
    tasks+=("$out/$name.toml $out/$name")
}
tasks=()
for row in "${rows[@]}"; do
    case $row in
        cycle)
            scene cycle_sr050 1 -e "s|^stress_ratio = 0.77|stress_ratio = 0.5\nultimate_load_n = ${PULT[1]}|" \
                -e "s|^jump_damage = 0.02|jump_damage = 0.0|" -e "s|^max_cycles = 1.0e6|max_cycles = 100|" ;;
        shipped)
            for s in 1 2 3; do
                scene shipped_seed$s $s -e "s|^stress_ratio = 0.77|stress_ratio = 0.77\nultimate_load_n = ${PULT[$s]}|"
            done ;;
        snapping)
            for s in 1 2 3; do
                scene snapping_seed$s $s \
                    -e "s|^softening_normal_mm = 0.02|softening_normal_mm = 0.005|" \
                    -e "s|^softening_shear_mm = 0.02|softening_shear_mm = 0.005|" \
                    -e "s|^paris_c = 1.8e-11|paris_c = 4.7e-35|" -e "s|^paris_m = 1.2|paris_m = 8|" \
                    -e "s|^omega = 0.84|omega = 0.84\nstress_intensity = \"transition\"\ntransition_damage = 0.3\ndisplacement = \"damage_only\"\nyield_cycles = \"plastic_and_fatigue\"|"
            done ;;
        reference)
            scene reference_sr090 1 -e "s|^stress_ratio = 0.77|stress_ratio = 0.9\nultimate_load_n = ${PULT[1]}|" \
                -e "s|^jump_damage = 0.02|jump_damage = 0.0|" -e "s|^max_cycles = 1.0e6|max_cycles = 1.0e4|" ;;
        *) echo "unknown row $row (cycle, shipped, snapping, reference)" >&2; exit 2 ;;
    esac
done
printf '%s\n' "${tasks[@]}" | xargs -P "$jobs" -L 1 sh -c \
    '[ -f "$2/summary.json" ] || "$0" run "$1" --out "$2" --quiet >"$2.log" 2>&1 || echo "failed: $1 (see $2.log)"' "$bin"
python3 - "$out" "${tasks[@]}" <<'EOF' | tee "$out/bench.csv"
import json, sys, os
print("run,verdict,cycles_to_failure,solved_cycles,wall_s,wall_per_solved_cycle_ms,"
      "factorisations,dynamic_settlements,dynamic_steps,explicit_holds,handover")
for task in sys.argv[2:]:
    d = task.split()[1]
    p = os.path.join(d, "summary.json")
    if not os.path.exists(p):
        print(f"{os.path.basename(d)},not run,,,,,,,,,")
        continue
    s = json.load(open(p))
    q = s["quasi_static"]
    st = q["stats"]
    verdict = "runout" if s["runout"] else s["failure_mode"]
    n = s["explicit_cycles"]
    print(f"{os.path.basename(d)},{verdict},{s['cycles_to_failure']:.0f},{n},{s['wall_s']:.1f},"
          f"{1e3 * s['wall_s'] / max(n, 1):.1f},{st['factorisations']},{st['dynamic_settlements']},"
          f"{st['dynamic_steps']},{q['explicit_holds']},{q['handover'] is not None}")
EOF
