#!/usr/bin/env bash
# Installs everything clic needs, now and later, on Debian 12 (bookworm). Idempotent.
#
#   sudo scripts/setup.sh            # or as root
#
# - Debian packages: ROS 1 (roscpp, rosbag, tf2, message packages, rviz, ...), Ceres, PCL, OpenCV,
#   yaml-cpp, SuiteSparse, nanoflann, gtest, google-benchmark, Xvfb.
# - evo (trajectory evaluation) from PyPI, into a virtual environment built on Debian's python3 with
#   --system-site-packages, so that ONE interpreter sees both Debian's ROS Python modules (rosbag,
#   genpy, sensor_msgs) and evo. scripts/env.sh finds it; nobody has to know about pyenv.
#
# Environment: CLIC_VENV (default /opt/clic/venv if it exists or as root, ~/.local/share/clic/venv
#              otherwise),
#              CLIC_SKIP_APT=1 to skip apt (e.g. when packages are known to be present).
set -euo pipefail

APT_PACKAGES=(
  # toolchain
  build-essential cmake pkg-config git ninja-build
  # ROS 1 (Debian's own packages)
  catkin ros-core-dev python3-catkin-pkg python3-rospkg python3-empy
  libroscpp-dev librosbag-dev librosbag-storage-dev rosbash rospack-tools
  python3-rosbag python3-roslaunch python3-rostest python3-rosnode python3-rostopic python3-rosservice python3-rospy
  libstd-msgs-dev libstd-srvs-dev libsensor-msgs-dev libnav-msgs-dev libgeometry-msgs-dev
  libvisualization-msgs-dev libtf2-msgs-dev
  python3-sensor-msgs python3-nav-msgs python3-geometry-msgs python3-std-msgs python3-tf2-msgs python3-visualization-msgs
  libtf2-dev libtf2-ros-dev libtf2-eigen-dev python3-tf2-ros
  libpcl-conversions-dev libpcl-msgs-dev libcv-bridge-dev python3-cv-bridge libimage-transport-dev
  libtopic-tools-dev rviz
  # math and perception libraries
  libeigen3-dev libceres-dev libsuitesparse-dev libgoogle-glog-dev libgflags-dev
  libpcl-dev libopencv-dev libyaml-cpp-dev libnanoflann-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # python side (simulator, evaluation)
  python3 python3-venv python3-pip python3-numpy python3-yaml python3-opencv python3-matplotlib python3-scipy
  # headless rviz screenshots
  xvfb x11-apps imagemagick
)

as_root() {
  if [ "$(id -u)" -eq 0 ]; then "$@"; elif command -v sudo >/dev/null; then sudo "$@"; else
    echo "setup.sh: need root (or sudo) to run: $*" >&2; return 1; fi
}

install_apt() {
  local missing=()
  for p in "${APT_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -eq 0 ]; then
    echo "setup.sh: all ${#APT_PACKAGES[@]} Debian packages present"
    return
  fi
  echo "setup.sh: installing ${#missing[@]} Debian packages: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  as_root apt-get update -qq
  as_root apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

install_evo() {
  # shellcheck disable=SC1091
  local venv
  venv="$(source "$(dirname "${BASH_SOURCE[0]}")/env.sh" >/dev/null 2>&1; echo "$CLIC_VENV")"
  if [ ! -x "$venv/bin/python" ]; then
    echo "setup.sh: creating $venv (Debian python3 + system site packages)"
    mkdir -p "$(dirname "$venv")"
    /usr/bin/python3 -m venv --system-site-packages "$venv"
  fi
  if "$venv/bin/python" -c 'import evo, rosbag, cv2' 2>/dev/null; then
    echo "setup.sh: evo present in $venv"
  else
    # numpy/scipy/matplotlib come from Debian (system site packages); pip only adds what is missing.
    # Pin numpy below 2 so Debian's cv2 (built against numpy 1.24) keeps working if pip upgrades it.
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check "numpy<2" evo
  fi
  "$venv/bin/python" -c 'import evo, rosbag, cv2; print("setup.sh: evo", evo.__version__, "ok; rosbag ok; cv2", cv2.__version__)'
}

[ "${CLIC_SKIP_APT:-0}" = 1 ] || install_apt
install_evo
