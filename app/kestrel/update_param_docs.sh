#!/usr/bin/env bash
# Rewrites the two texts made from the parameter tables: app/kestrel/kestrel.example.yaml
# (kestrel --print-config) and the key reference in README.md between its params markers
# (kestrel --print-params). tests/app fails while either differs from the tables.
#   app/kestrel/update_param_docs.sh build/host-release/app/kestrel/kestrel
set -euo pipefail
k=${1:?usage: update_param_docs.sh KESTREL_BINARY}
src=$(cd "$(dirname "$0")/../.." && pwd)
"$k" --print-config > "$src/app/kestrel/kestrel.example.yaml"
ref=$(mktemp); trap 'rm -f "$ref"' EXIT
"$k" --print-params > "$ref"
python3 - "$src/README.md" "$ref" <<'PY'
import sys
readme, ref = sys.argv[1], open(sys.argv[2]).read()
text = open(readme).read()
begin, end = "<!-- params:begin (kestrel --print-params) -->\n", "<!-- params:end -->"
a, b = text.index(begin), text.index(end)
open(readme, "w").write(text[:a + len(begin)] + ref + text[b:])
PY
echo "updated app/kestrel/kestrel.example.yaml and README.md"
