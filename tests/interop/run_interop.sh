#!/usr/bin/env bash
# Interop check of Kestrel's MAVLink codec against node-mavlink (pinned in package-lock.json).
# Usage: run_interop.sh [--script NAME.js] [emulator args...] <path to interop_tool>
#   (a cross build passes its CMAKE_CROSSCOMPILING_EMULATOR first). --script runs another
#   node-mavlink check of this folder (gcs_emulator.js: <path to kestrel-sim>) instead of
#   interop.js. Exit 0 pass, 1 fail, 77 skipped (node not installed).
set -euo pipefail
src="${BASH_SOURCE[0]}"
case "$src" in */*) here="$(cd "${src%/*}" && pwd)" ;; *) here="$(pwd)" ;; esac
script=interop.js
if [ "${1:-}" = "--script" ]; then script="$2"; shift 2; fi
[ $# -ge 1 ] || { echo "usage: run_interop.sh [--script NAME.js] [emulator...] <interop_tool>" >&2; exit 2; }
if ! command -v node >/dev/null 2>&1; then
  echo "interop: node is not installed - skipped"
  exit 77
fi
if [ ! -d "$here/node_modules/node-mavlink" ] || [ ! -d "$here/node_modules/mavlink-mappings" ]; then
  if ! command -v npm >/dev/null 2>&1; then
    echo "interop: node is installed but npm is not - cannot install node-mavlink" >&2
    exit 1
  fi
  (cd "$here" && npm ci --no-audit --no-fund --loglevel=error)
fi
exec node "$here/$script" "$@"
