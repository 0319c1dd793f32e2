#!/usr/bin/env bash
# The test command of the README: installs what the tests need when it is missing, then runs
# `cargo test` (extra arguments are passed on to it).
#
# Outside Rust, the tests need Debian's `chromium` (the report bundle is opened in headless
# Chromium, and every shipped SVG is rendered there) and PyPI's `meshio` (VTK files are read
# back with it). Without root, apt-get runs through sudo.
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
exec cargo test "$@"
