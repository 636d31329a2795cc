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
for d in abc -5 nan 0 inf 5s ""; do
  "${kc[@]}" --config "$example" --check-config --duration "$d" > "$t/dur.log" 2>&1; [ $? -eq 2 ] || fail "--duration '$d' did not exit 2"
  grep -qF -- "--duration '$d' is not a positive number of seconds" "$t/dur.log" || { cat "$t/dur.log"; fail "no message for --duration '$d'"; }
done
# An unsupported rangefinder baud rate is refused with the config, naming the key (at open it
# has no errno: a message must never be strerror(0) "Success").
{ printf 'YUV4MPEG2 W16 H16 F30:1 C420jpeg\nFRAME\n'; head -c 384 /dev/zero; } > "$t/tiny.y4m"
printf '%%YAML:1.0\n---\ncamera:\n  source: y4m\n  device: %s\n  width: 16\n  height: 16\nfcu:\n  port: /dev/ptmx\nrangefinder:\n  source: tfmini\n  port: /dev/ptmx\n  baud: 12345\n' "$t/tiny.y4m" > "$t/rf.yaml"
"${kc[@]}" --config "$t/rf.yaml" --duration 1 > "$t/rf.log" 2>&1; [ $? -eq 2 ] || { cat "$t/rf.log"; fail "bad rangefinder baud did not exit 2"; }
grep -q "rangefinder.baud: 12345 is not a supported baud rate" "$t/rf.log" || { cat "$t/rf.log"; fail "rangefinder baud error text"; }
grep -q "Success" "$t/rf.log" && fail "rangefinder error says Success"
echo "kestrel CLI error paths: ok"
