#!/usr/bin/env bash
# Proves the memory audit bites: builds a fake build tree whose algo library allocates with
# operator new, and one with a 128 KiB stack frame, and checks that the audit fails on each and
# passes on a clean one.   audit_selftest.sh <c++ compiler> <audit script>
set -euo pipefail
cxx=${1:?compiler}; audit=${2:?audit script}
t=$(mktemp -d); trap 'rm -rf "$t"' EXIT
mk() {  # mk <dir> <source>
  local d="$t/$1/algo/x/CMakeFiles/kestrel_algo_x.dir"
  mkdir -p "$d" "$t/$1/app"
  printf '%s\n' "$2" > "$d/x.cpp"
  (cd "$d" && "$cxx" -std=c++20 -O2 -fstack-usage -c x.cpp -o x.cpp.o && ar rcs "$t/$1/algo/x/libkestrel_algo_x.a" x.cpp.o)
}
mk clean 'int f(int a) { volatile int b[16]; b[0] = a; return b[0]; }'
mk alloc 'int* f(int a) { return new int(a); }'
mk stack 'int f(int i) { volatile char big[128 * 1024]; big[i] = 1; return big[i / 2]; }'
empty=$(mktemp); trap 'rm -rf "$t" "$empty"' EXIT
bash "$audit" "$t/clean" --allowlist "$empty" > "$t/clean.log" || { cat "$t/clean.log"; echo "selftest: clean tree failed"; exit 1; }
if bash "$audit" "$t/alloc" --allowlist "$empty" > "$t/alloc.log"; then cat "$t/alloc.log"; echo "selftest: injected allocation NOT detected"; exit 1; fi
grep -q "FAIL: libkestrel_algo_x.a:x.cpp.o _Znw" "$t/alloc.log" || { cat "$t/alloc.log"; echo "selftest: wrong failure"; exit 1; }
if bash "$audit" "$t/stack" --allowlist "$empty" > "$t/stack.log"; then cat "$t/stack.log"; echo "selftest: 128 KiB frame NOT detected"; exit 1; fi
grep -q "stack frames over" "$t/stack.log" || { cat "$t/stack.log"; echo "selftest: wrong failure"; exit 1; }
# The allow-list lets a justified entry through.
printf 'libkestrel_algo_x.a:x.cpp.o _Znwm  # selftest: justified init-time allocation\n' > "$t/allow.txt"
bash "$audit" "$t/alloc" --allowlist "$t/allow.txt" > "$t/allowed.log" || { cat "$t/allowed.log"; echo "selftest: allow-list ignored"; exit 1; }
echo "audit selftest: injected allocation and oversized frame detected, allow-list honoured"
