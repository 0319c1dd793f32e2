#!/usr/bin/env bash
# Wall time of the quick P–S–N campaign (an ensemble of the quick cyclic scene over stress
# ratios) run locally and through Slurm, and a check that both give the same ensemble.csv.
#
#   bash benches/slurm_psn.sh [samples] [stress ratios]     (default 4 and 0.77,0.85)
#   EXPLICIT=1 bash benches/slurm_psn.sh                    (explicit cycles, the reference)
#
# Uses the Slurm that SLURM_CONF (or the default configuration) names; without one, starts
# the local one-node Slurm of scripts/local-slurm.sh (root or sudo) and stops it at the end.
# Prints a markdown table (docs/cluster.md).
set -euo pipefail
cd "$(dirname "$0")/.."
samples=${1:-4}
ratios=${2:-0.77,0.85}
bin=${CEMDEM:-target/release/cemdem}
[ -x "$bin" ] || cargo build --release
tmp=$(mktemp -d)
scene=data/scenes/quick_cyclic.toml
if [ -n "${EXPLICIT:-}" ]; then
    sed -e "s|\"../gradings/|\"$(pwd)/data/gradings/|" \
        -e 's|^solver = "quasi_static"|solver = "explicit"|' "$scene" >"$tmp/scene.toml"
    scene=$tmp/scene.toml
fi
if ! sinfo -h >/dev/null 2>&1; then
    bash scripts/local-slurm.sh start >/dev/null
    export SLURM_CONF=${CEMDEM_SLURM_DIR:-/tmp/cemdem-slurm}/slurm.conf
    trap 'bash scripts/local-slurm.sh stop' EXIT
    trap 'exit 130' INT TERM
fi
cores=$(nproc)
runs=$((samples * $(echo "$ratios" | tr ',' '\n' | wc -l)))
t0=$(date +%s.%N)
"$bin" ensemble "$scene" --samples "$samples" --stress-ratios "$ratios" --threads "$cores" \
    --out "$tmp/local" >/dev/null
t1=$(date +%s.%N)
"$bin" ensemble "$scene" --samples "$samples" --stress-ratios "$ratios" --out "$tmp/slurm" \
    --backend slurm --cpus-per-task 1 --poll-s 1 >/dev/null 2>&1
t2=$(date +%s.%N)
same=no
cmp -s "$tmp/local/ensemble.csv" "$tmp/slurm/ensemble.csv" && same=yes
member_s=$(python3 -c "import json;print(round(json.load(open('$tmp/local/summary.json'))['member_wall_s'],1))")
printf '| backend | member runs | cores | wall (s) |\n|---|---|---|---|\n'
printf '| local (rayon, %s threads) | %s | %s | %.1f |\n' "$cores" "$runs" "$cores" "$(python3 -c "print($t1 - $t0)")"
printf '| Slurm, one node (1 CPU per task) | %s | %s | %.1f |\n' "$runs" "$cores" "$(python3 -c "print($t2 - $t1)")"
printf '\nSum of member wall times (local): %s s. ensemble.csv identical: %s.\n' "$member_s" "$same"
rm -rf "$tmp"
