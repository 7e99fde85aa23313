#!/usr/bin/env bash
# `cmake --install` into a temporary prefix, then what a user of the installed
# tree meets (docs/install.md):
#   - bin/ holds every program of <build>/bin, and the tree holds the headers,
#     libraries, CMake package, jar, Python types, data, docs and systemd unit;
#   - nothing installed names the build or the source tree (text files; ELF
#     RUNPATHs), and the installed programs read the installed data: a setting
#     changed in the installed config/ shows in --print-config;
#   - a program of somebody else's finds the package with find_package(vsgrasp),
#     includes every installed header, links vsgrasp::perception and the others,
#     and runs (tests/install/consumer);
#   - the systemd unit names the installed launcher and passes
#     `systemd-analyze verify`.
#
#   install_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$(cd "$1" && pwd)
source=$(cd "$2" && pwd)
tmp=$(mktemp -d /tmp/vsgrasp-install-test.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
prefix=$tmp/prefix
fail() { echo "FAIL: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$prefix" --strip > "$tmp/install.log" ||
  { cat "$tmp/install.log" >&2; fail "cmake --install failed"; }

# Every program of <build>/bin, and nothing else, in bin/.
diff <(ls "$build/bin") <(ls "$prefix/bin") > "$tmp/bin.diff" ||
  { cat "$tmp/bin.diff" >&2; fail "bin/ of the install differs from $build/bin (< build, > install)"; }

for f in \
  include/vsgrasp/common/math/kinematics.h \
  include/vsgrasp/common/mark/payload.h \
  include/vsgrasp/perception/mark_detector.h \
  include/vsgrasp/lcmtypes/channels.h \
  include/vsgrasp/vsgrasp_lcm/image_t.hpp \
  lib/libvsgrasp_math.a lib/libvsgrasp_mark.a lib/libvsgrasp_perception.a \
  lib/cmake/vsgrasp/vsgraspConfig.cmake \
  lib/cmake/vsgrasp/vsgraspConfigVersion.cmake \
  lib/cmake/vsgrasp/vsgraspTargets.cmake \
  lib/python3/dist-packages/vsgrasp_lcm/__init__.py \
  lib/python3/dist-packages/vsgrasp_lcm/servo_status_t.py \
  lib/systemd/system/vsgrasp-robot.service \
  share/java/vsgrasp_lcmtypes.jar \
  share/vsgrasp/config/sim.launch share/vsgrasp/config/robot.launch \
  share/vsgrasp/config/controller/default.yaml \
  share/vsgrasp/simulator/models/home.xml \
  share/vsgrasp/simulator/scenarios/randomized.json \
  share/vsgrasp/lcmtypes/image_t.lcm \
  share/vsgrasp/tools/plot/vsgrasp_plot.py \
  share/doc/vsgrasp/README.md share/doc/vsgrasp/method.md; do
  [ -e "$prefix/$f" ] || fail "$f is not installed"
done

# Nothing installed refers to the trees it was made from.
while IFS= read -r -d '' f; do
  if [[ $(head -c 4 "$f" | tr -d '\0') == $'\x7fELF' ]]; then
    if [[ $(readelf -d "$f" 2>/dev/null | grep -E 'RPATH|RUNPATH' || true) =~ $build|$source ]]; then
      fail "$f has a RUNPATH into the build or source tree"
    fi
  elif grep -qF -e "$build" -e "$source" "$f"; then
    fail "$f names the build or source tree: $(grep -nF -e "$build" -e "$source" "$f" | head -1)"
  fi
done < <(find "$prefix" -type f ! -name '*.a' ! -name '*.jar' -print0)

# The installed programs read the installed data, not the source tree.
"$prefix/bin/vsgrasp-kin" --help > /dev/null || fail "installed vsgrasp-kin --help failed"
"$prefix/bin/vsgrasp-launch" --check "$prefix/share/vsgrasp/config/sim.launch" > /dev/null ||
  fail "installed vsgrasp-launch --check sim.launch failed"
printf 'rate_hz: 73.5\n' > "$prefix/share/vsgrasp/config/controller/install-test.yaml"
settings=$("$prefix/bin/vsgrasp-controller" --config install-test --print-config)
grep -qx 'rate_hz: 73.5' <<< "$settings" ||
  fail "installed vsgrasp-controller does not read the installed config/"
python3 -I -c 'import sys; sys.path.insert(0, sys.argv[1]); import vsgrasp_lcm; vsgrasp_lcm.servo_status_t().encode()' \
  "$prefix/lib/python3/dist-packages" || fail "the installed Python types do not import"

# Somebody else's program against the installed package.
mkdir -p "$tmp/consumer"
cp "$source/tests/install/consumer/CMakeLists.txt" "$source/tests/install/consumer/consumer.cc" "$tmp/consumer/"
(cd "$prefix/include/vsgrasp" && find . -name '*.h' -o -name '*.hpp' | sort |
  sed 's|^\./\(.*\)|#include "\1"|') > "$tmp/consumer/all_headers.h"
[ "$(wc -l < "$tmp/consumer/all_headers.h")" -gt 40 ] || fail "too few headers installed"
cmake -S "$tmp/consumer" -B "$tmp/consumer/build" -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_BUILD_TYPE=Release > "$tmp/configure.log" 2>&1 ||
  { cat "$tmp/configure.log" >&2; fail "find_package(vsgrasp) against the installed tree failed"; }
cmake --build "$tmp/consumer/build" > "$tmp/build.log" 2>&1 ||
  { cat "$tmp/build.log" >&2; fail "the consumer does not build against the installed tree"; }
out=$("$tmp/consumer/build/consumer") || fail "the consumer failed: $out"
echo "consumer: $out"

# The systemd unit.
unit=$prefix/lib/systemd/system/vsgrasp-robot.service
grep -qx "ExecStart=$prefix/bin/vsgrasp-launch --run-dir /var/lib/vsgrasp/runs \${VSGRASP_LAUNCH_FILE}" "$unit" ||
  fail "the unit does not start the installed launcher: $(grep ExecStart "$unit")"
grep -qx "Environment=VSGRASP_LAUNCH_FILE=$prefix/share/vsgrasp/config/robot.launch" "$unit" ||
  fail "the unit does not default to the installed robot.launch"
grep -qx 'KillMode=mixed' "$unit" || fail "the unit must signal the launcher alone (KillMode=mixed)"
if command -v systemd-analyze > /dev/null; then
  systemd-analyze verify "$unit" || fail "systemd-analyze verify $unit"
else
  echo "note: systemd-analyze not installed (package systemd); unit not verified by systemd"
fi
echo "install test: ok ($(du -sh "$prefix" | cut -f1) installed)"
