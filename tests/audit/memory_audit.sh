#!/usr/bin/env bash
# Static-memory audit of a Kestrel build (GCC with -fstack-usage).
#   memory_audit.sh <build-dir> [--stack-limit BYTES] [--allowlist FILE] [--nm NM] [--size SIZE]
# Fails (exit 1) if
#   - any project function's stack frame exceeds the limit (default 65536 bytes),
#   - any function in algo/ has an unbounded ("dynamic") frame (VLA / alloca),
#   - `nm -u` of a kestrel_algo_* library shows malloc/calloc/realloc/operator new/__cxa_throw,
#     except the entries in the allow-list (object file + symbol + reason, one per line).
# Prints static RAM (.data + .bss) and code size (.text) per firmware binary and per library,
# and the 10 largest stack frames.
set -euo pipefail
build=${1:?usage: memory_audit.sh <build-dir> [--stack-limit N] [--allowlist F]}
shift
limit=65536
allow="$(dirname "$0")/alloc_allowlist.txt"
NM=${NM:-nm}
SIZE=${SIZE:-size}
while [ $# -gt 0 ]; do
  case "$1" in
    --stack-limit) limit=$2; shift 2 ;;
    --allowlist) allow=$2; shift 2 ;;
    --nm) NM=$2; shift 2 ;;
    --size) SIZE=$2; shift 2 ;;
    *) echo "memory_audit: unknown option $1" >&2; exit 2 ;;
  esac
done
[ -d "$build" ] || { echo "memory_audit: no build directory $build" >&2; exit 2; }
fail=0

echo "== stack frames (-fstack-usage), limit $limit bytes"
# Project .su files only: objects of rtos_shim, algo, hal, app (tests and benchmarks excluded).
mapfile -t su < <(find "$build" -name '*.su' -path '*CMakeFiles*' \
                  \( -path '*/rtos_shim/*' -o -path '*/algo/*' -o -path '*/hal/*' -o -path '*/app/*' \) \
                  -not -path '*/app/bench/*' -not -path '*/tests/*' | sort)
if [ ${#su[@]} -eq 0 ]; then
  echo "memory_audit: no .su files under $build (configure with KESTREL_STACK_USAGE=ON, GCC, no sanitizer)" >&2
  exit 2
fi
# Line format: file:line:col:function<TAB>bytes<TAB>static|dynamic|dynamic,bounded
frames=$(for f in "${su[@]}"; do
  layer=$(case "$f" in */algo/*) echo algo ;; */hal/*) echo hal ;; */app/*) echo app ;; *) echo rt ;; esac)
  awk -F'\t' -v layer="$layer" '{print $2 "\t" $3 "\t" layer "\t" $1}' "$f"
done | sort -t$'\t' -k1,1nr)
echo "largest frames:"
head -10 <<<"$frames" | awk -F'\t' '{printf "  %8d  %-16s %-5s %s\n", $1, $2, $3, $4}'
over=$(echo "$frames" | awk -F'\t' -v lim="$limit" '$1 > lim')
if [ -n "$over" ]; then
  echo "FAIL: stack frames over $limit bytes:"; echo "$over" | sed 's/^/  /'; fail=1
fi
# Eigen's own kernels use alloca for temporaries, bounded by EIGEN_STACK_ALLOCATION_LIMIT (set in
# the top-level CMakeLists.txt; above it Eigen uses the heap, which the allocation guard catches).
unbounded=$(echo "$frames" | awk -F'\t' '$2 == "dynamic" && $3 == "algo" && $4 !~ /\/eigen3\/Eigen\//')
eigen_dyn=$(echo "$frames" | awk -F'\t' '$2 == "dynamic" && $3 == "algo" && $4 ~ /\/eigen3\/Eigen\//' | grep -c . || true)
echo "Eigen kernels with alloca frames in algo (bounded by EIGEN_STACK_ALLOCATION_LIMIT): $eigen_dyn"
if [ -n "$unbounded" ]; then
  echo "FAIL: unbounded (dynamic) stack frames in algo:"; echo "$unbounded" | sed 's/^/  /'; fail=1
fi
echo "functions audited: $(echo "$frames" | grep -c . || true)"

echo "== heap and exception symbols in algo libraries (nm -u)"
pattern='^(malloc|calloc|realloc|aligned_alloc|posix_memalign|_Znw[jm].*|_Zna[jm].*|__cxa_throw|__cxa_allocate_exception)$'
mapfile -t algo_libs < <(find "$build" -name 'libkestrel_algo_*.a' | sort)
for lib in "${algo_libs[@]}"; do
  # nm -A prints "archive:object: U symbol" (GNU nm: "archive:object:         U symbol")
  while read -r obj sym; do
    [ -n "$sym" ] || continue
    key="$(basename "$lib"):$obj $sym"
    if [ -f "$allow" ] && grep -v '^#' "$allow" | awk '{print $1 " " $2}' | grep -qxF "$key"; then
      echo "  allowed: $key ($(grep -F "$key" "$allow" | sed 's/.*# *//' | head -1))"
    else
      echo "FAIL: $key  ($(echo "$sym" | c++filt))"; fail=1
    fi
  done < <("$NM" -u -A "$lib" 2>/dev/null | sed -E 's/^[^:]*:([^:]*):[[:space:]]*U[[:space:]]+/\1 /' | awk -v p="$pattern" '$2 ~ p')
done
echo "algo libraries checked: ${#algo_libs[@]}"

echo "== static RAM and code size (bytes)"
printf '  %-34s %10s %10s %10s %12s\n' binary text data bss "static RAM"
mapfile -t exes < <(find "$build/app" -maxdepth 3 -type f -executable -name 'kestrel*' 2>/dev/null | sort)
for e in "${exes[@]}"; do
  "$SIZE" -B "$e" | awk -v n="$(basename "$e")" 'NR==2 {printf "  %-34s %10d %10d %10d %12d\n", n, $1, $2, $3, $2+$3}'
done
printf '  %-34s %10s %10s %10s %12s\n' library text data bss "static RAM"
mapfile -t libs < <(find "$build" -name 'libkestrel_*.a' | sort)
for l in "${libs[@]}"; do
  "$SIZE" -B -t "$l" 2>/dev/null | awk -v n="$(basename "$l")" '/\(TOTALS\)/ {printf "  %-34s %10d %10d %10d %12d\n", n, $1, $2, $3, $2+$3}'
done

if [ $fail -ne 0 ]; then echo "memory audit: FAILED"; exit 1; fi
echo "memory audit: passed"
