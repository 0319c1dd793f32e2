#!/usr/bin/env bash
# Model-form study of the fatigue law: which forms reproduce the seed paper's fatigue
# behaviours on the full-size beam (docs/fatigue_law.md)?
#
# Runs data/scenes/four_point_cyclic.toml (200 × 50 mm, seed-paper parameters, SR 0.77)
# with the quasi-static cycle solver on packings 1, 2 and 3, one variant of the fatigue law
# per folder. Each variant changes the forms named in VARIANTS below; the rest are the
# defaults. P_ult of each packing is given (its shipped monotonic peak at the scene's
# settings), so no run repeats the monotonic test. Two runs at a time, one thread each.
# A folder that already has its summary.json is not rerun. Table:
#   python3 scripts/fatigue_forms_table.py <out-dir>
#
#   bash benches/fatigue_forms.sh [out-dir] [variant ...]
#       (default reports/fatigue_forms, every variant)
#   SR=0.9 SEEDS="1 3" bash benches/fatigue_forms.sh /tmp/f90 damage_only
#   SCENE=data/scenes/quick_cyclic.toml bash benches/fatigue_forms.sh reports/fatigue_forms_quick
#       (the half-size beam; each run measures P_ult of its packing first)
#   PARIS_M=8 PARIS_C=4.7e-35 SCENE=… bash benches/fatigue_forms.sh /tmp/m8 damage_only
#       (another Paris exponent and coefficient than the scene's 1.2 and 1.8e-11)
#   TRANSITION_DAMAGE=0.3 … damage_only_transition
#       (D_t of the transition ΔK; default the scene's, 0.5)
#   OMEGA=0.92 FAILURE_RATIO=0.05 …
#       (the fatigue criterion ω instead of the scene's 0.84; the modulus ratio that ends
#       the test instead of 0.5, so that a run goes on to its collapse)
#   SOFTENING_MM=0.005 …
#       (the bonds' normal and shear softening lengths u_c instead of the scene's 0.02 mm;
#       the full-size runs then measure P_ult of their packing first, as its strength
#       changes with u_c)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-reports/fatigue_forms}
shift || true
bin=${CEMDEM:-target/release/cemdem}
[ -x "$bin" ] || cargo build --release
sr=${SR:-0.77}
seeds=${SEEDS:-1 2 3}
jobs=${JOBS:-2}
scene_src=${SCENE:-data/scenes/four_point_cyclic.toml}
paris_m=${PARIS_M:-1.2}
paris_c=${PARIS_C:-1.8e-11}
softening=${SOFTENING_MM:-}
full=false
[ "$scene_src" = data/scenes/four_point_cyclic.toml ] && [ -z "$softening" ] && full=true
soften=()
[ -n "$softening" ] && soften=(-e "s|^softening_normal_mm = 0.02|softening_normal_mm = $softening|"
    -e "s|^softening_shear_mm = 0.02|softening_shear_mm = $softening|")

# name: stress_intensity displacement criterion [off: the plain damage–plasticity law]
#       [tire: yield_cycles = "plastic_and_fatigue", a yielding cycle tires the bond too]
declare -A VARIANTS=(
    [plain]="nominal flow fixed off"
    [flow]="nominal flow fixed"
    [effective]="effective flow fixed"
    [crack_length]="crack_length flow fixed"
    [evolving]="nominal flow evolving"
    [damage_only]="nominal damage_only fixed"
    [force_preserving]="nominal force_preserving fixed"
    [damage_only_effective]="effective damage_only fixed"
    [damage_only_crack_length]="crack_length damage_only fixed"
    [force_preserving_effective]="effective force_preserving fixed"
    [damage_only_transition]="transition damage_only fixed"
    [damage_only_transition_tire]="transition damage_only fixed tire"
    [damage_only_tire]="nominal damage_only fixed tire"
)
# P_ult (N) of packings 1–3 (reports/four_point_cyclic*/summary.json, ultimate_load_n).
declare -A PULT=([1]=61.318116453959256 [2]=27.31766985683662 [3]=42.16675334494762)

names=("$@")
[ ${#names[@]} -gt 0 ] || names=(plain flow effective crack_length evolving damage_only
    force_preserving damage_only_effective damage_only_crack_length force_preserving_effective)

grading=$(pwd)/data/gradings/
tasks=()
for name in "${names[@]}"; do
    [ -n "${VARIANTS[$name]:-}" ] || { echo "unknown variant $name" >&2; exit 2; }
    read -r si disp crit flags <<<"${VARIANTS[$name]}"
    enabled=true
    yield_cycles=plastic
    for flag in ${flags:-}; do
        case $flag in
            off) enabled=false ;;
            tire) yield_cycles=plastic_and_fatigue ;;
        esac
    done
    for s in $seeds; do
        dir=$out/$name/seed$s
        [ -f "$dir/summary.json" ] && continue
        mkdir -p "$out/$name"
        scene=$out/$name/seed$s.toml
        pult=""
        if $full; then
            [ -n "${PULT[$s]:-}" ] || { echo "no P_ult for packing $s" >&2; exit 2; }
            pult="\nultimate_load_n = ${PULT[$s]}"
        fi
        extra=""
        if [ "$si" = transition ] && [ -n "${TRANSITION_DAMAGE:-}" ]; then
            extra="\ntransition_damage = $TRANSITION_DAMAGE"
        fi
        omega=${OMEGA:-0.84}
        failure=""
        [ -n "${FAILURE_RATIO:-}" ] && failure="\nfailure_modulus_ratio = $FAILURE_RATIO"
        sed -e "s|\"../gradings/|\"$grading|" \
            -e "s|^seed = 1|seed = $s|" \
            -e "s|^stress_ratio = 0.77|stress_ratio = $sr$pult$failure|" \
            -e "s|^paris_c = 1.8e-11|paris_c = $paris_c|" \
            -e "s|^paris_m = 1.2|paris_m = $paris_m|" \
            -e "s|^omega = 0.84|omega = $omega\nenabled = $enabled\nstress_intensity = \"$si\"\ndisplacement = \"$disp\"\ncriterion = \"$crit\"\nyield_cycles = \"$yield_cycles\"$extra|" \
            -e "s|^\[numerics\]|[numerics]\nthreads = 1|" \
            "${soften[@]}" "$scene_src" >"$scene"
        tasks+=("$scene $dir")
    done
done
[ ${#tasks[@]} -gt 0 ] || { echo "nothing to run in $out"; exit 0; }
printf '%s\n' "${tasks[@]}" | xargs -P "$jobs" -L 1 sh -c \
    '"$0" run "$1" --out "$2" --quiet >"$2.log" 2>&1 || echo "failed: $1 (see $2.log)"' "$bin"
echo "table: python3 scripts/fatigue_forms_table.py $out"
