#!/usr/bin/env bash
# The board binary's error paths: clear messages and non-zero exits, never a crash.
set -u
k=${1:?kestrel binary}; example=${2:?example config}
# Cross builds run the binary through the emulator ctest was configured with (qemu-user).
read -r -a kc <<< "${KESTREL_EMULATOR:-}"
kc+=("$k")
t=$(mktemp -d); trap 'rm -rf "$t"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
"${kc[@]}" --config "$example" --check-config > "$t/ok.log" 2>&1 || { cat "$t/ok.log"; fail "example config rejected"; }
"${kc[@]}" > "$t/none.log" 2>&1; [ $? -eq 2 ] || fail "missing --config did not exit 2"
grep -q -- "--config FILE is required" "$t/none.log" || fail "no message for missing --config"
"${kc[@]}" --config /nonexistent.yaml > "$t/missing.log" 2>&1; [ $? -eq 2 ] || fail "missing file did not exit 2"
grep -q "cannot open" "$t/missing.log" || fail "no message for a missing file"
printf '%%YAML:1.0\n---\nfcu:\n  baud: 12345\n  bogus: 1\ncamera:\n  source: usb\n  width: -4\nwheels: 3\n' > "$t/bad.yaml"
"${kc[@]}" --config "$t/bad.yaml" > "$t/bad.log" 2>&1; [ $? -eq 2 ] || fail "bad config did not exit 2"
for want in "fcu.baud: 12345 is not a supported baud rate" "fcu.bogus: unknown key" "camera.source: 'usb' is not one of" \
            "camera.width:" "wheels: unknown section"; do
  grep -qF "$want" "$t/bad.log" || { cat "$t/bad.log"; fail "missing message: $want"; }
done
printf '%%YAML:1.0\n---\ncamera:\n  calibration: %s/nocal.yaml\n' "$t" > "$t/nocal.yaml.cfg"
"${kc[@]}" --config "$t/nocal.yaml.cfg" --check-config > "$t/nocal.log" 2>&1; [ $? -eq 2 ] || fail "missing calibration did not exit 2"
grep -q "calibration" "$t/nocal.log" || fail "no message for a missing calibration"
printf '%%YAML:1.0\n---\ncamera:\n  source: y4m\n  device: /nonexistent.y4m\nfcu:\n  port: /nonexistent-tty\n' > "$t/dev.yaml"
"${kc[@]}" --config "$t/dev.yaml" --duration 1 > "$t/dev.log" 2>&1; [ $? -eq 1 ] || fail "missing camera did not exit 1"
grep -q "camera /nonexistent.y4m" "$t/dev.log" || { cat "$t/dev.log"; fail "no message for a missing camera"; }
echo "kestrel CLI error paths: ok"
