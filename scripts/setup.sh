#!/usr/bin/env bash
# Set up everything dressbot needs on a fresh Debian machine (run as root or with sudo):
# system packages (only when missing), the virtual environment .venv/, and the package with its
# pinned dependencies (constraints.txt). Safe to run again: it refreshes what is there.
set -euo pipefail
cd "$(dirname "$0")/.."

need_apt=()
have_pkg() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q "install ok installed"; }
for pkg in espeak-ng libegl1 libgl1 libosmesa6 libgles2 sox; do
  have_pkg "$pkg" || need_apt+=("$pkg")
done
# ROS 1 (dressbot.ros, `dressbot ros serve`, the ROS tests): Debian's packages, linked into .venv below
if [ "${DRESSBOT_ROS:-1}" = "1" ]; then
  for pkg in ros-core python3-rospy python3-rostest python3-genpy python3-std-msgs python3-std-srvs \
             python3-sensor-msgs python3-geometry-msgs python3-tf2-msgs ros-std-msgs ros-geometry-msgs; do
    have_pkg "$pkg" || need_apt+=("$pkg")
  done
fi
if [ "${DRESSBOT_BROWSER:-1}" = "1" ]; then
  for pkg in chromium; do have_pkg "$pkg" || need_apt+=("$pkg"); done
fi
if [ ${#need_apt[@]} -gt 0 ]; then
  echo "setup: installing system packages: ${need_apt[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${need_apt[@]}" >/dev/null
fi

PY=${PYTHON:-python3}
[ -x .venv/bin/python ] || "$PY" -m venv .venv
.venv/bin/python -m pip install -q --upgrade "pip>=24" 2>&1 | grep -v "is ignored" || true
.venv/bin/python -m pip install -q -c constraints.txt -e ".[dev,fast,viewer,ray,stats,envs]" 2>&1 | grep -v "is ignored" || true
.venv/bin/python -c "import dressbot, mujoco; print('setup: dressbot', dressbot.__version__, 'with mujoco', mujoco.__version__)"
# compile the numba kernels once (kept next to the sources), so the first `dressbot reproduce` does not
.venv/bin/python -m dressbot.tasks.warm
if [ "${DRESSBOT_ROS:-1}" = "1" ]; then
  # only the ROS modules (and Python packages the venv lacks) are linked, appended after the venv's own
  .venv/bin/python -m dressbot.ros.env --venv .venv
  .venv/bin/python -m dressbot.ros.messages
fi
