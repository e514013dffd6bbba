#!/usr/bin/env bash
# Create (or bring up to date) the project venv from nothing: idempotent, safe to re-run.
# The venv is the ROS 2 prefix: the ros-jazzy-* wheels install share/ament_index into it.
set -euo pipefail
# pip on these machines warns about absent local index mirrors; keep real messages only.
quiet_pip() { "$@" 2> >(grep -v "^WARNING: Location" >&2); }
root=$(cd "$(dirname "$0")/.." && pwd)
venv=${SPACEBOT_VENV:-$root/.venv}
py=${PYTHON:-python3.11}
command -v "$py" >/dev/null || py=python3

if [ ! -x "$venv/bin/python" ]; then
  echo "bootstrap: creating $venv with $("$py" --version)" >&2
  "$py" -m venv "$venv"
  quiet_pip "$venv/bin/python" -m pip install -q --upgrade "pip==26.3" >&2
fi

stamp="$venv/.spacebot-deps"
want=$(cat "$root/requirements.txt" "$root/requirements-dev.txt" | sha256sum | cut -c1-16)
if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  echo "bootstrap: installing pinned dependencies" >&2
  quiet_pip "$venv/bin/python" -m pip install -q -r "$root/requirements.txt" -r "$root/requirements-dev.txt" >&2
  echo "$want" > "$stamp"
fi

if [ -x "$root/scripts/build_interfaces.sh" ]; then
  SPACEBOT_VENV="$venv" "$root/scripts/build_interfaces.sh"
fi

# Non-editable install: pip -e skips data_files (ament marker, package.xml, lib/ launchers).
src_hash=$(cd "$root" && { git ls-files -co --exclude-standard -- spacebot_ros config launchers msg_defs setup.py setup.cfg package.xml resource 2>/dev/null \
  | xargs -r sha256sum 2>/dev/null; } | sha256sum | cut -c1-16)
pkg_stamp="$venv/.spacebot-pkg"
if [ "$(cat "$pkg_stamp" 2>/dev/null)" != "$src_hash" ]; then
  echo "bootstrap: installing spacebot_ros into $venv" >&2
  quiet_pip "$venv/bin/python" -m pip install -q --no-deps --no-build-isolation --force-reinstall "$root" >&2
  echo "$src_hash" > "$pkg_stamp"
fi
