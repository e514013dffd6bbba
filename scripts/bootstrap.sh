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

# A checkout is installed as `colcon build --symlink-install` would: pip installs the package
# once (ament marker, package.xml, config/, lib/ launchers, console scripts: what pip -e would
# skip), then the Python package and the shared files are pointed back at this checkout, so an
# edit to any source or config file takes effect at once, without a reinstall. Reinstalled only
# when what pip itself generates changes (entry points, launchers, data file lists).
inst_hash=$(cd "$root" && { git ls-files -co --exclude-standard -- setup.py setup_entries.py setup.cfg package.xml resource launchers 2>/dev/null \
  | xargs -r sha256sum 2>/dev/null; } | sha256sum | cut -c1-16)
pkg_stamp="$venv/.spacebot-pkg"
site=$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')
if [ "$(cat "$pkg_stamp" 2>/dev/null)" != "$inst_hash" ] || [ ! -f "$site/spacebot_ros-checkout.pth" ]; then
  echo "bootstrap: installing spacebot_ros into $venv (symlinked to $root)" >&2
  quiet_pip "$venv/bin/python" -m pip install -q --no-deps --no-build-isolation --force-reinstall "$root" >&2
  rm -rf "$site/spacebot_ros" "$root/build"
  echo "$root" > "$site/spacebot_ros-checkout.pth"
  share="$venv/share/spacebot_ros"
  for item in config msg_defs package.xml; do
    rm -rf "${share:?}/$item"
    ln -s "$root/$item" "$share/$item"
  done
  echo "$inst_hash" > "$pkg_stamp"
fi

# The example plugin distribution (examples/spacebot_example_plugins: a user's own controller
# and planner, found through entry points), installed editable as a user would, so the tests
# exercise the plugin path end to end. Reinstalled when its pyproject changes.
plug="$root/examples/spacebot_example_plugins"
plug_stamp="$venv/.spacebot-example-plugins"
plug_hash=$(sha256sum "$plug/pyproject.toml" | cut -c1-16)
if [ -f "$plug/pyproject.toml" ] && { [ "$(cat "$plug_stamp" 2>/dev/null)" != "$plug_hash" ] \
    || ! "$venv/bin/python" -c 'import spacebot_example_plugins' 2>/dev/null; }; then
  echo "bootstrap: installing the example plugins (pip install -e $plug)" >&2
  quiet_pip "$venv/bin/python" -m pip install -q --no-deps --no-build-isolation -e "$plug" >&2
  echo "$plug_hash" > "$plug_stamp"
fi

# The compiled steps (numba, cache=True: identification/normal_kernels.py,
# dynamics/schur_kernels.py, dynamics/rk4_kernels.py, dynamics/momentum_kernels.py,
# planning/eq19_kernels.py, control/law_kernels.py, control/s5_kernels.py, metrics.py) are compiled here, once per checkout, into
# its __pycache__ (~15 s), so that no run, test or realtime node pays that at its start; when
# they are cached already this reads them (~1 s).
"$venv/bin/python" -c 'import spacebot_ros.identification.normal_kernels as i, spacebot_ros.dynamics.schur_kernels as d, spacebot_ros.control.law_kernels as c, spacebot_ros.dynamics.rk4_kernels as r, spacebot_ros.dynamics.momentum_kernels as m, spacebot_ros.planning.eq19_kernels as e, spacebot_ros.control.s5_kernels as s, spacebot_ros.metrics as x; i.warm_up(); d.warm_up(); c.warm_up(); r.warm_up(); m.warm_up(); e.warm_up(); s.warm_up(); x.warm_up()'
