#!/usr/bin/env bash
# Side by side: cemdem and YADE step the same 5 000 bonded discs in four-point bending, one
# thread each, and the ratio of their costs per bonded contact-step is printed.
#
#   benches/vs_yade.sh [steps]        (default 2000; run from the repository root)
#
# Needs YADE (Debian: apt-get install -y --no-install-recommends yade) and the peer files in
# ../shared/peers (override with PEERS=<dir>). Both codes read the same disc file and bond every
# pair closer than 1.05 (r1 + r2): 5 000 discs, 11 315 bonds. What differs is listed at the end.
set -euo pipefail
steps="${1:-2000}"
peers="${PEERS:-../shared/peers}"
cache="${YADE_CACHE:-/tmp/yade-cache}"
discs="$peers/beam_5000_discs.txt"
command -v yade >/dev/null || { echo "yade not found: apt-get install -y --no-install-recommends yade" >&2; exit 2; }
[ -f "$discs" ] || { echo "peer disc file $discs not found (set PEERS)" >&2; exit 2; }
mkdir -p "$cache"
# The peer script looks up its packing under this name; giving it the shared file makes both
# codes step exactly the same discs.
cp "$discs" "$cache/rand2_L0.2_H0.05_n5000_f0.25_s1.txt"

cargo build --release --quiet
csv="$(mktemp)"
target/release/cemdem bench --disc-file "$discs" --steps "$steps" --repeats 3 --threads 1 --csv "$csv" >&2
cem_ns=$(awk -F, 'NR==2 {print $5}' "$csv")
cem_bonds=$(awk -F, 'NR==2 {print $3}' "$csv")
rm -f "$csv"

yade_line=$(yade -n -x -j1 "$peers/yade_beam_4pb.py" --steps "$steps" --cache-dir "$cache" 2>/dev/null | grep '^RESULT ' | sed 's/^RESULT //')
yade_ns=$(python3 -c 'import json,sys; print(json.loads(sys.argv[1])["ns_per_contact_step"])' "$yade_line")
yade_contacts=$(python3 -c 'import json,sys; print(json.loads(sys.argv[1])["contacts_start"])' "$yade_line")

python3 - "$cem_ns" "$cem_bonds" "$yade_ns" "$yade_contacts" <<'PY'
import sys
cem, cb, yade, yc = float(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4])
print(f"cemdem: {cem:8.1f} ns per bonded contact-step ({cb} bonds, 1 thread)")
print(f"YADE:   {yade:8.1f} ns per contact-step ({yc} interactions, 1 thread)")
print(f"ratio YADE / cemdem: {yade / cem:.1f}")
PY
cat <<'TXT'
Differences (same discs, same bond rule, same rig geometry, one thread each):
- YADE steps 3D spheres with the out-of-plane motion blocked (6 DOF kept per body, 3D geometry,
  quaternions); cemdem steps 2D discs (3 DOF).
- YADE runs its general engine loop (collider, functor dispatch, Python-configured engines);
  cemdem runs one fused pass over its contiguous bond list.
- Bond laws differ: YADE CohFrictMat (elastic-brittle normal/shear strengths, elastic bending
  and twisting moments); cemdem the damage–plasticity law (elastic fast path in both runs, since
  the beams are barely loaded) with a bending spring.
- Masses differ (spheres against discs of the scene thickness), so the time steps differ; the
  cost per step does not depend on it.
TXT
