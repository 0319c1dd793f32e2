#!/usr/bin/env bash
# The test command of the README: installs what the tests need when it is missing, then runs
# `cargo test` (extra arguments are passed on to it).
#
# Outside Rust, the tests need Debian's `chromium` (the report bundle is opened in headless
# Chromium, and every shipped SVG is rendered there) and PyPI's `meshio` (VTK files are read
# back with it). Without root, apt-get runs through sudo.
#
# The Slurm tests (tests/slurm.rs) need a Slurm that `sinfo` answers. When none does and this
# user can start daemons (root or sudo), scripts/local-slurm.sh starts a one-node Slurm on
# localhost (installing Debian's slurm-wlm and munge if missing) and stops it on exit.
# Otherwise those tests are skipped, unless CEMDEM_REQUIRE_SLURM is set (CI sets it).
set -euo pipefail
cd "$(dirname "$0")/.."
SUDO=""
if [ "$(id -u)" -ne 0 ] && command -v sudo >/dev/null 2>&1; then SUDO="sudo"; fi
if [ ! -x "${CEMDEM_CHROMIUM:-/usr/bin/chromium}" ]; then
  echo "== installing Debian's chromium (report-bundle and figure tests)"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq chromium >/dev/null
fi
if ! python3 -c "import meshio" >/dev/null 2>&1; then
  echo "== installing meshio from PyPI (VTK test)"
  python3 -m pip install -q meshio || python3 -m pip install -q --user meshio
fi
if ! sinfo -h >/dev/null 2>&1 && { [ "$(id -u)" -eq 0 ] || [ -n "$SUDO" ]; }; then
  echo "== starting a one-node Slurm on localhost (Slurm tests)"
  bash scripts/local-slurm.sh start
  export SLURM_CONF=${CEMDEM_SLURM_DIR:-/tmp/cemdem-slurm}/slurm.conf
  trap 'bash scripts/local-slurm.sh stop' EXIT
  trap 'exit 130' INT TERM
fi
cargo test "$@"
