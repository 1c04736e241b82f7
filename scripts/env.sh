# Source this file (bash): it puts Debian's /usr/bin ahead of pyenv for catkin/ROS tools, picks the
# Python that sees both ROS modules and evo, and sources the build's devel space if it exists.
#   source scripts/env.sh        # then: rosrun clic ..., roslaunch clic ..., evo_ape ...
# Variables: CLIC_ROOT, CLIC_BUILD_DIR (default $CLIC_ROOT/_build; rosrun ignores <package>/build/), CLIC_VENV, CLIC_PYTHON.
CLIC_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export CLIC_ROOT
export CLIC_BUILD_DIR="${CLIC_BUILD_DIR:-$CLIC_ROOT/_build}"

# catkin's CMake and the ROS Python tools need Debian's python3, not a pyenv shim.
case ":$PATH:" in
  :/usr/bin:*) ;;
  *) export PATH="/usr/bin:$PATH" ;;
esac

# The evo virtual environment made by scripts/setup.sh (Debian python3 + system site packages).
clic_default_venv() {
  if [ -n "${CLIC_VENV:-}" ]; then echo "$CLIC_VENV"
  elif [ -x /opt/clic/venv/bin/python ] || [ "$(id -u)" -eq 0 ]; then echo /opt/clic/venv
  else echo "${HOME}/.local/share/clic/venv"; fi
}
export CLIC_VENV="$(clic_default_venv)"
if [ -x "$CLIC_VENV/bin/python" ]; then
  export CLIC_PYTHON="$CLIC_VENV/bin/python"
  case ":$PATH:" in
    *":$CLIC_VENV/bin:"*) ;;
    *) export PATH="$PATH:$CLIC_VENV/bin" ;;  # evo_ape & co., after /usr/bin
  esac
else
  export CLIC_PYTHON=/usr/bin/python3
fi

if [ -f "$CLIC_BUILD_DIR/devel/setup.bash" ]; then
  # ROS's profile hooks read unset variables: relax `set -u` while sourcing, then restore it.
  case $- in *u*) _clic_nounset=1; set +u ;; *) _clic_nounset=0 ;; esac
  # shellcheck disable=SC1091
  source "$CLIC_BUILD_DIR/devel/setup.bash"
  [ "$_clic_nounset" = 1 ] && set -u
  unset _clic_nounset
fi
