#!/usr/bin/env bash
# OpenCV-module audit: firmware may use OpenCV core, imgproc and video only.
#   opencv_audit.sh <opencv-lib-dir> <file>...   (files: firmware executables and project libraries)
# Fails if an executable lists a libopencv_* other than core/imgproc/video in its DT_NEEDED, or
# if any file references a symbol that only a forbidden module (calib3d, features2d, dnn, ...)
# defines. (Debian's libopencv_video.so itself depends on calib3d and dnn for its tracking API;
# that transitive dependency is OpenCV's packaging, not a use by Kestrel, and is reported.)
set -euo pipefail
libdir=${1:?usage: opencv_audit.sh <opencv-lib-dir> <file>...}
shift
NM=${NM:-nm}
READELF=${READELF:-readelf}
fail=0
forbidden_syms=$(mktemp); trap 'rm -f "$forbidden_syms"' EXIT
for m in calib3d features2d dnn flann highgui imgcodecs videoio objdetect photo stitching ml; do
  so=$(ls "$libdir"/libopencv_${m}.so.* 2>/dev/null | head -1 || true)
  [ -n "$so" ] || continue
  "$NM" -D --defined-only "$so" | awk -v m="$m" '{print $3 " " m}' >> "$forbidden_syms"
done
sort -u -o "$forbidden_syms" "$forbidden_syms"
echo "forbidden-module symbols known: $(wc -l < "$forbidden_syms")"
for f in "$@"; do
  [ -e "$f" ] || { echo "FAIL: $f does not exist"; fail=1; continue; }
  if "$READELF" -h "$f" 2>/dev/null | grep -q 'EXEC\|DYN'; then
    needed=$("$READELF" -d "$f" | sed -n 's/.*Shared library: \[\(libopencv_[a-z0-9]*\).*/\1/p' | sort -u | tr '\n' ' ')
    echo "$(basename "$f"): needs ${needed:-no OpenCV}"
    for n in $needed; do
      case "$n" in libopencv_core|libopencv_imgproc|libopencv_video) ;;
        *) echo "FAIL: $(basename "$f") links $n"; fail=1 ;; esac
    done
    undef=$("$NM" -D -u "$f" 2>/dev/null | awk '{print $2}' | sed 's/@.*//' | sort -u)
  else
    undef=$("$NM" -u "$f" 2>/dev/null | awk '{print $2}' | sort -u)
  fi
  hits=$(join <(echo "$undef") "$forbidden_syms" || true)
  if [ -n "$hits" ]; then
    echo "FAIL: $(basename "$f") uses symbols of a forbidden OpenCV module:"
    echo "$hits" | head -20 | while read -r s m; do echo "  [$m] $(echo "$s" | c++filt)"; done
    fail=1
  fi
done
video=$(ls "$libdir"/libopencv_video.so.* 2>/dev/null | head -1 || true)
if [ -n "$video" ]; then
  echo "note: $(basename "$video") itself needs: $("$READELF" -d "$video" | sed -n 's/.*\[\(libopencv_[a-z0-9]*\).*/\1/p' | tr '\n' ' ')"
fi
if [ $fail -ne 0 ]; then echo "opencv audit: FAILED"; exit 1; fi
echo "opencv audit: passed ($# files)"
