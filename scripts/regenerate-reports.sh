#!/usr/bin/env bash
# Regenerates the shipped figures and tables that can be rebuilt cheaply from stored results:
# calibrations from their run databases, ensembles from their member files, studies from
# their cached references (the settings rerun), and the quick and full-size monotonic runs.
# Numbers must not change: compare the summaries and tables with git diff afterwards (only
# wall times differ). Run from the repository root; about 20 minutes on 2 cores.
set -euo pipefail
cargo build --release --quiet
b=target/release/cemdem
[ -n "${CARGO_TARGET_DIR:-}" ] && b="$CARGO_TARGET_DIR/release/cemdem"
for c in twin_small twin_small_monotonic twin_small_monotonic_lhs20 twin_small_monotonic_lhs8 \
         twin_small_fatigue_at_truth twin_small_fatigue_at_truth_wide twin_small_fatigue_at_truth_x2; do
  "$b" calibrate "calibrations/$c.toml" --out "reports/calibration/$c" --threads 1 > /dev/null
done
"$b" design reports/calibration/twin_small --out reports/calibration/twin_small/design \
  --material "twin_small (calibrated model, generated twin data)" > /dev/null
"$b" report reports/calibration/twin_small > /dev/null
"$b" ensemble data/scenes/four_point_monotonic.toml --samples 16 --out reports/ensembles/four_point_monotonic_16 --resume > /dev/null
"$b" ensemble data/scenes/quick_cyclic.toml --samples 3 --stress-ratios 0.77,0.85,0.9 --out reports/ensembles/quick_cyclic_psn --resume > /dev/null
"$b" ensemble data/scenes/quick_cyclic.toml --samples 8 --stress-ratios 0.77 --out reports/ensembles/quick_cyclic_sr077_8 --resume > /dev/null
"$b" run data/scenes/quick_cyclic.toml --out reports/quick_cyclic --threads 1 --quiet
"$b" run data/scenes/four_point_monotonic.toml --out reports/four_point_monotonic --threads 1 --quiet
"$b" study time-step    data/scenes/quick_monotonic.toml --out reports/fidelity/time-step --threads 1
"$b" study loading-rate data/scenes/quick_monotonic.toml --out reports/fidelity/loading-rate --threads 1
"$b" study damping      data/scenes/quick_monotonic.toml --out reports/fidelity/damping --threads 1
"$b" study resolution   data/scenes/quick_monotonic.toml --out reports/fidelity/resolution --samples 6
"$b" study mass-floor   data/scenes/four_point_monotonic.toml --out reports/fidelity/mass-floor --threads 1
"$b" study cycle-jump   data/scenes/study_cycle_jump.toml --out reports/fidelity/cycle-jump --threads 1
"$b" study cycle-jump   data/scenes/quick_cyclic.toml --out reports/fidelity/cycle-jump-quick --threads 1
"$b" report reports/fidelity > /dev/null
