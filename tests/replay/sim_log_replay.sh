#!/usr/bin/env bash
# kestrel-sim with the flight recorder on (the bundled 'square' scenario, --config with a
# recorder: section), then kestrel-replay --log twice: every recorded output (tracks, selection,
# setpoints, FCU bytes) must be reproduced and the two replays' files must be byte-identical.
set -u
sim=${1:?kestrel-sim}; replay=${2:?kestrel-replay}; scenarios=${3:?scenario dir}
t=$(mktemp -d); trap 'rm -rf "$t"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
# The shipped configuration plus a recorder: section, given as Kestrel's own YAML (--config).
printf '%%YAML:1.0\n---\nrecorder:\n  enabled: true\n  dir: %s/log\n  sync: false\n  ring_mib: 64\n  flush_kib: 8192\n' "$t" > "$t/app.yaml"
"$sim" --scenario square --config "$t/app.yaml" --duration 6 --no-video --out "$t/sim" > "$t/sim.log" 2>&1
ls "$t"/log/*.klog > /dev/null 2>&1 || { cat "$t/sim.log"; fail "kestrel-sim wrote no flight log"; }
"$replay" --log "$t/log" --out "$t/a" > "$t/a.log" 2>&1 || { cat "$t/a.log"; fail "replay a exited non-zero"; }
"$replay" --log "$t/log" --out "$t/b" > "$t/b.log" 2>&1 || { cat "$t/b.log"; fail "replay b exited non-zero"; }
cat "$t/a.log"
grep -q "identical -> MATCH" "$t/a.log" || fail "replayed outputs differ from the recording"
grep -q "replayed -> MATCH" "$t/a.log" || fail "replayed FCU bytes differ from the recording"
for f in setpoints.csv tracks.txt summary.json; do cmp -s "$t/a/$f" "$t/b/$f" || fail "$f differs between two replays"; done
[ "$(wc -l < "$t/a/setpoints.csv")" -gt 100 ] || fail "too few setpoints replayed"
echo "sim log replay: ok"
