#!/usr/bin/env bash
# check_package.sh BUILD_DIR VERSION DEB_ARCH [LIB_TRIPLE]
# Builds kestrel_<VERSION>_<DEB_ARCH>.deb with cpack from BUILD_DIR (already built) and checks it.
# KESTREL_EMULATOR (e.g. "qemu-aarch64") runs a cross build's binary.
# With KESTREL_DEB=path, checks that package instead of building one.
set -uo pipefail
build=$(cd "$1" && pwd) version=$2 arch=$3 triple=${4:-}
src=$(cd "$(dirname "$0")/../.." && pwd)
work=$(mktemp -d /tmp/kestrel-pkg-XXXXXX)
trap 'rm -rf "$work"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
ok() { echo "ok: $*"; }

deb=${KESTREL_DEB:-}
if [ -z "$deb" ]; then
  (cd "$work" && cpack --config "$build/CPackConfig.cmake" -B "$work/out" >"$work/cpack.log" 2>&1) ||
    { cat "$work/cpack.log"; echo "FAIL: cpack"; exit 1; }
  deb="$work/out/kestrel_${version}_${arch}.deb"
fi
[ -f "$deb" ] || { ls "$work/out" 2>/dev/null; echo "FAIL: no $(basename "$deb")"; exit 1; }
ok "built $(basename "$deb")"

# --- contents -----------------------------------------------------------------------------
dpkg-deb -c "$deb" >"$work/contents" || fail "dpkg-deb -c"
for f in ./usr/bin/kestrel ./usr/bin/kestrel-replay ./usr/bin/kestrel-eval ./etc/kestrel/kestrel.yaml \
         ./lib/systemd/system/kestrel.service ./var/lib/kestrel/; do
  grep -q " $f\$" "$work/contents" && ok "contains $f" || fail "missing $f"
done
grep -E ' \./usr/bin/kestrel$' "$work/contents" | grep -q '^-rwxr-xr-x' || fail "/usr/bin/kestrel not 0755"

# --- control fields -----------------------------------------------------------------------
field() { dpkg-deb -f "$deb" "$1"; }
[ "$(field Package)" = kestrel ] && ok "Package: kestrel" || fail "Package: $(field Package)"
[ "$(field Version)" = "$version" ] && ok "Version: $version" || fail "Version: $(field Version)"
[ "$(field Architecture)" = "$arch" ] && ok "Architecture: $arch" || fail "Architecture: $(field Architecture)"
depends=$(field Depends)
echo "Depends: $depends"
mkdir -p "$work/ctl"
dpkg-deb -e "$deb" "$work/ctl"
grep -qx /etc/kestrel/kestrel.yaml "$work/ctl/conffiles" 2>/dev/null && ok "conffile /etc/kestrel/kestrel.yaml" ||
  fail "/etc/kestrel/kestrel.yaml is not a conffile"
for s in postinst prerm postrm; do
  [ -x "$work/ctl/$s" ] && sh -n "$work/ctl/$s" && ok "$s present and parses" || fail "$s missing or broken"
done

# --- Depends against the binaries' shared libraries -------------------------------------
root="$work/root"
dpkg-deb -x "$deb" "$root" || fail "dpkg-deb -x"
dep_names=$(echo "$depends" | tr ',' '\n' | sed -E 's/^ *//; s/ .*//')
for b in kestrel kestrel-replay kestrel-eval; do
  for so in $(readelf -d "$root/usr/bin/$b" | sed -nE 's/.*\(NEEDED\).*\[(.*)\]/\1/p'); do
    path=""
    for d in ${triple:+/usr/lib/$triple /lib/$triple} /usr/lib /lib; do
      [ -e "$d/$so" ] && { path="$d/$so"; break; }
    done
    [ -n "$path" ] || { fail "$b: $so not found for $arch"; continue; }
    # dpkg knows a file by the path its package ships (/lib or /usr/lib: merged /usr).
    owner=""
    real=$(readlink -f "$path")
    for q in "$path" "$real" "${path#/usr}" "${real#/usr}" "/usr${path#/usr}" "/usr${real#/usr}"; do
      owner=$(dpkg-query -S "$q" 2>/dev/null | head -1 | sed -E 's/[:,].*//')
      [ -n "$owner" ] && break
    done
    if [ -z "$owner" ]; then fail "$b: no package owns $path"; continue; fi
    echo "$dep_names" | grep -qx "$owner" && ok "$b needs $so from $owner (in Depends)" ||
      fail "$b needs $so from $owner, which Depends does not name"
  done
done

# --- the unit -----------------------------------------------------------------------------
unit="$root/lib/systemd/system/kestrel.service"
key() { grep -E "^$1=" "$unit" | tail -1 | cut -d= -f2-; }
[ "$(key ExecStartPre)" = "/usr/bin/kestrel --config /etc/kestrel/kestrel.yaml --check-config" ] &&
  ok "ExecStartPre checks the config" || fail "ExecStartPre: $(key ExecStartPre)"
[ "$(key ExecStart)" = "/usr/bin/kestrel --config /etc/kestrel/kestrel.yaml" ] || fail "ExecStart: $(key ExecStart)"
[ "$(key Type)" = notify ] || fail "Type: $(key Type) (the watchdog needs notify)"
[ "$(key Restart)" = on-failure ] || fail "Restart: $(key Restart)"
[ "$(key User)" = kestrel ] || fail "User: $(key User)"
[ -n "$(key WatchdogSec)" ] || fail "no WatchdogSec"
for c in CAP_SYS_NICE CAP_IPC_LOCK; do
  key AmbientCapabilities | grep -qw "$c" || fail "AmbientCapabilities lacks $c"
done
[ "$(key WorkingDirectory)" = /var/lib/kestrel ] || fail "WorkingDirectory: $(key WorkingDirectory)"
if command -v systemd-analyze >/dev/null 2>&1; then
  # verify resolves ExecStart= and the default dependencies (sysinit.target, ...) under the root:
  # a copy of the scratch root with this machine's systemd units beside the package's.
  vroot="$work/vroot"
  mkdir -p "$vroot/usr/bin" "$vroot/lib/systemd/system"
  cp -a /lib/systemd/system/. "$vroot/lib/systemd/system/" 2>/dev/null
  cp "$root/usr/bin/kestrel" "$vroot/usr/bin/"
  cp "$unit" "$vroot/lib/systemd/system/"
  unit_v="$vroot/lib/systemd/system/kestrel.service"
  if out=$(SYSTEMD_LOG_LEVEL=warning systemd-analyze verify --man=no --root="$vroot" "$unit_v" 2>&1) && [ -z "$out" ]; then
    ok "systemd-analyze verify"
  else
    echo "$out"
    fail "systemd-analyze verify"
  fi
else
  fail "systemd-analyze not installed (apt-get install systemd)"
fi

# --- maintainer scripts, against stubs that log what they were asked -------------------
stubs="$work/stubs"
mkdir -p "$stubs"
for c in groupadd useradd usermod chown chmod systemctl; do
  printf '#!/bin/sh\necho "%s $*" >>"%s/calls"\n' "$c" "$work" >"$stubs/$c"
done
printf '#!/bin/sh\nexit 2\n' >"$stubs/getent"  # no kestrel user or group yet
chmod +x "$stubs"/*
PATH="$stubs:$PATH" sh "$work/ctl/postinst" configure "" || fail "postinst configure exited $?"
grep -q '^groupadd --system kestrel$' "$work/calls" && ok "postinst creates the kestrel group" || fail "no group"
if grep -E '^useradd --system .*--groups dialout,video .* kestrel$' "$work/calls" >/dev/null; then
  ok "postinst creates the kestrel system user in dialout and video"
else
  fail "postinst: no system user kestrel in dialout,video"; cat "$work/calls"
fi
grep -q '^chown kestrel:kestrel /var/lib/kestrel$' "$work/calls" || fail "postinst does not hand /var/lib/kestrel over"
rm -f "$work/calls"
printf '#!/bin/sh\necho "kestrel:x:999:999::/var/lib/kestrel:/usr/sbin/nologin"\n' >"$stubs/getent"
PATH="$stubs:$PATH" sh "$work/ctl/postinst" configure 0.0.9 || fail "postinst upgrade exited $?"
grep -q '^usermod --append --groups dialout,video kestrel$' "$work/calls" && ok "upgrade keeps the user, adds the groups" ||
  fail "upgrade: user not updated"
grep -q '^useradd' "$work/calls" && fail "upgrade creates the user again"

# --- the installed binary on the installed configuration -----------------------------
# The binary and its config come from the package; the shared libraries from this machine.
read -r -a emu <<<"${KESTREL_EMULATOR:-}"
if out=$("${emu[@]}" "$root/usr/bin/kestrel" --config "$root/etc/kestrel/kestrel.yaml" --check-config 2>&1); then
  echo "$out"
  echo "$out" | grep -q 'is valid' && ok "installed kestrel --check-config on the installed config" ||
    fail "--check-config said: $out"
else
  echo "$out"
  fail "installed kestrel --check-config failed"
fi
cmp -s "$root/etc/kestrel/kestrel.yaml" "$src/app/kestrel/kestrel.example.yaml" && ok "config is the example YAML" ||
  fail "/etc/kestrel/kestrel.yaml differs from app/kestrel/kestrel.example.yaml"

echo "$fails failure(s)"
[ $fails -eq 0 ]
