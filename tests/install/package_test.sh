#!/usr/bin/env bash
# The Debian package (cmake/VsgraspPackaging.cmake): CPack builds it from the
# build tree; it must depend on exactly the Debian packages scripts/install-deps
# installs less the build-only ones, each a package Debian has; unpacked into a
# scratch root (dpkg -x, no installation), its programs run from there and
# read the data beside them.
#
#   package_test.sh BUILD_DIR SOURCE_DIR "BUILD_ONLY_PACKAGES"
set -euo pipefail
build=$(cd "$1" && pwd)
source=$(cd "$2" && pwd)
build_only=" $3 "
tmp=$(mktemp -d /tmp/vsgrasp-package-test.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

cpack --config "$build/CPackConfig.cmake" -B "$tmp/out" > "$tmp/cpack.log" 2>&1 ||
  { cat "$tmp/cpack.log" >&2; fail "cpack failed"; }
debs=("$tmp"/out/vsgrasp_*.deb)
[ ${#debs[@]} -eq 1 ] && [ -f "${debs[0]}" ] || fail "cpack made no single vsgrasp_*.deb: ${debs[*]}"
deb=${debs[0]}

# Depends: every package of scripts/deps/packages.txt but the build-only ones.
expected=$(sed 's/#.*//' "$source/scripts/deps/packages.txt" | awk 'NF {print $1}' |
  while read -r p; do [[ $build_only == *" $p "* ]] || echo "$p"; done | sort)
actual=$(dpkg-deb -f "$deb" Depends | tr ',' '\n' | sed 's/^ *//; s/ *$//' | sort)
diff <(echo "$expected") <(echo "$actual") > "$tmp/depends.diff" ||
  { cat "$tmp/depends.diff" >&2; fail "Depends differs from install-deps' packages (< expected, > package)"; }
while read -r p; do
  apt-cache show "$p" > /dev/null 2>&1 || dpkg-query -W "$p" > /dev/null 2>&1 ||
    fail "Depends names '$p', which is not a Debian package here"
done <<< "$actual"
[ "$(dpkg-deb -f "$deb" Package)" = vsgrasp ] || fail "package name"

# Unpacked, not installed: the programs find their data beside them.
root=$tmp/root
dpkg -x "$deb" "$root"
"$root/usr/bin/vsgrasp-kin" --help > /dev/null || fail "vsgrasp-kin --help from the package failed"
"$root/usr/bin/vsgrasp-launch" --check "$root/usr/share/vsgrasp/config/sim.launch" ||
  fail "vsgrasp-launch --check sim.launch from the package failed"
# robot.launch names the robot's drivers; --check passes, or names only
# programs that this build does not make (a robot's own).
if ! out=$("$root/usr/bin/vsgrasp-launch" --check "$root/usr/share/vsgrasp/config/robot.launch" 2>&1); then
  missing=$(sed -n "s/.*program '\([^']*\)' not found.*/\1/p" <<< "$out")
  [ -n "$missing" ] || fail "vsgrasp-launch --check robot.launch: $out"
  [ ! -e "$build/bin/$missing" ] || fail "robot.launch: '$missing' is built but not in the package"
  echo "robot.launch: needs $missing (not built by vsgrasp)"
else
  echo "$out"
fi
grep -q "ExecStart=/usr/bin/vsgrasp-launch " "$root/usr/lib/systemd/system/vsgrasp-robot.service" ||
  fail "the packaged unit does not start /usr/bin/vsgrasp-launch"
echo "package test: ok: $(basename "$deb"), $(stat -c %s "$deb") bytes," \
  "Installed-Size $(dpkg-deb -f "$deb" Installed-Size) KiB, $(dpkg-deb -c "$deb" | grep -vc '/$') files"
