#!/usr/bin/env bash
# Build the spacebot_msgs interface package (msg_defs/) with plain CMake against the pip
# ros-jazzy-* wheels and install it into the venv, which is the ROS prefix (no colcon here).
#
# Idempotent: a stamp keyed on the contents of msg_defs/, requirements-interfaces.txt and this
# script skips the build while the installed files are all present. Quiet on success (one
# line); on failure prints the tail of the log and exits non-zero.
#
#   SPACEBOT_VENV   venv to build against and install into (default: <repo>/.venv)
#   SPACEBOT_BUILD_JOBS   parallel compile jobs (default 2)
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
self="$root/scripts/$(basename "${BASH_SOURCE[0]}")"
venv=${SPACEBOT_VENV:-$root/.venv}
src="$root/msg_defs"
req="$root/requirements-interfaces.txt"

if [ ! -x "$venv/bin/python" ]; then
  echo "build_interfaces: FAILED: no python at $venv/bin/python (run scripts/bootstrap.sh)" >&2
  exit 1
fi
venv=$(cd "$venv" && pwd)
py="$venv/bin/python"
stamp="$venv/.spacebot-msgs"
manifest="$venv/.spacebot-msgs-manifest"
log="$venv/.spacebot-msgs-build.log"

# One build per venv at a time (bootstrap and a test run may race).
exec 9>"$venv/.spacebot-msgs.lock"
flock 9

key=$({
  (cd "$src" && find . -type f ! -path '*/__pycache__/*' -print0 | LC_ALL=C sort -z |
    xargs -0 sha256sum)
  sha256sum <"$req"
  sha256sum <"$self"
} | sha256sum | cut -c1-16)

up_to_date() {
  [ "$(cat "$stamp" 2>/dev/null)" = "$key" ] && [ -s "$manifest" ] || return 1
  local f
  while IFS= read -r f || [ -n "$f" ]; do
    [ -z "$f" ] || [ -e "$f" ] || return 1
  done <"$manifest"
}

if up_to_date; then
  echo "build_interfaces: spacebot_msgs up to date in $venv ($key)"
  exit 0
fi

fail() {
  echo "build_interfaces: FAILED: $1 (full log: $log)" >&2
  echo "----- last 60 lines of the log -----" >&2
  tail -n 60 "$log" >&2
  exit 1
}

t0=$(date +%s)
: >"$log"
rm -f "$stamp"

"$py" -m pip install -q -r "$req" >>"$log" 2>&1 || fail "pip install -r $req"

# The wheels' Python-generator exports name the wheel builder's include dirs
# (/opt/python/cp311-cp311/...); point them at this interpreter's and numpy's.
"$py" - "$venv" >>"$log" 2>&1 <<'EOF' || fail "patching rosidl_generator_py exports"
import glob
import os
import re
import sys
import sysconfig

import numpy

prefix = sys.argv[1]
py_inc = sysconfig.get_paths()["include"]
np_inc = numpy.get_include()
pattern = os.path.join(prefix, "share", "*", "cmake", "export_*__rosidl_generator_pyExport.cmake")
line_re = re.compile(r'(INTERFACE_INCLUDE_DIRECTORIES ")([^"]*)(")')


def fix(entry: str) -> str:
    if os.path.isdir(entry):
        return entry
    if re.search(r"numpy/(_core|core)/include$", entry):
        return np_inc
    if re.search(r"include/python3\.\d+$", entry):
        return py_inc
    return entry


changed = 0
for path in sorted(glob.glob(pattern)):
    with open(path) as fh:
        text = fh.read()
    new = line_re.sub(lambda m: m[1] + ";".join(fix(e) for e in m[2].split(";")) + m[3], text)
    if new != text:
        with open(path, "w") as fh:
            fh.write(new)
        changed += 1
print(f"patched {changed} pyExport files -> {py_inc}; {np_inc}")
EOF

tmp=$(mktemp -d "${TMPDIR:-/tmp}/spacebot_msgs-build.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
export CMAKE_PREFIX_PATH="$venv"
export AMENT_PREFIX_PATH="$venv"
export PATH="$venv/bin:$PATH"

{
  cmake -S "$src" -B "$tmp/build" \
    -DCMAKE_INSTALL_PREFIX="$venv" \
    -DCMAKE_BUILD_TYPE=Release \
    -DBUILD_TESTING=OFF \
    -DPython3_EXECUTABLE="$py" \
    -DPython3_FIND_VIRTUALENV=ONLY
} >>"$log" 2>&1 || fail "cmake configure"
cmake --build "$tmp/build" -j "${SPACEBOT_BUILD_JOBS:-2}" >>"$log" 2>&1 || fail "cmake build"

# Remove what the previous build installed, so a deleted .msg does not linger in the prefix.
if [ -s "$manifest" ]; then
  while IFS= read -r f || [ -n "$f" ]; do
    case "$f" in "$venv"/*) rm -f "$f" ;; esac
  done <"$manifest"
fi
cmake --install "$tmp/build" >>"$log" 2>&1 || fail "cmake install"
cp "$tmp/build/install_manifest.txt" "$manifest"

# Import every type from a clean environment, as the nodes will (no extra variables).
names=$(cd "$src/msg" && ls -- *.msg | sed 's/\.msg$//' | paste -sd, -)
env -u AMENT_PREFIX_PATH -u CMAKE_PREFIX_PATH "$py" -c "from spacebot_msgs.msg import $names" \
  >>"$log" 2>&1 || fail "import check of spacebot_msgs.msg ($names)"

echo "$key" >"$stamp"
echo "build_interfaces: built spacebot_msgs into $venv in $(($(date +%s) - t0)) s ($key)"
