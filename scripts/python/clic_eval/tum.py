"""Reading TUM trajectory files ("t x y z qx qy qz qw") into evo trajectories.

evo's own reader insists on exactly eight columns and reports no line numbers; this one ignores
extra columns, can read positions only (ground truth from a prism or a total station), sorts by
time and names the file and line of anything it cannot read.
"""

import math
from pathlib import Path

import numpy as np
from evo.core.trajectory import PoseTrajectory3D

POSITION_COLUMNS = 4  # t x y z
POSE_COLUMNS = 8  # t x y z qx qy qz qw
MIN_QUATERNION_NORM = 1e-6


class TumError(Exception):
    """A TUM file is missing, empty or has a line that cannot be read."""


def _parse_line(path, number, line, columns):
    """Returns the first ``columns`` numbers of one data line, or raises TumError."""
    fields = line.replace(",", " ").split()
    if len(fields) < columns:
        raise TumError(f"{path}:{number}: expected at least {columns} columns "
                       f"({'t x y z' if columns == POSITION_COLUMNS else 't x y z qx qy qz qw'}),"
                       f" found {len(fields)}: {line.strip()!r}")
    try:
        values = [float(field) for field in fields[:columns]]
    except ValueError as error:
        raise TumError(f"{path}:{number}: not a number ({error}): {line.strip()!r}") from None
    if not all(math.isfinite(value) for value in values):
        raise TumError(f"{path}:{number}: non-finite value: {line.strip()!r}")
    return values


def _read_rows(path, columns):
    """Returns an (n, columns) array of the data lines of ``path`` and their line numbers."""
    path = Path(path)
    if not path.is_file():
        raise TumError(f"{path}: no such file")
    rows, numbers = [], []
    with path.open("r", encoding="utf-8", errors="replace") as stream:
        for number, line in enumerate(stream, start=1):
            stripped = line.strip()
            if not stripped or stripped.startswith("#"):
                continue
            rows.append(_parse_line(path, number, line, columns))
            numbers.append(number)
    if not rows:
        raise TumError(f"{path}: empty file (no pose lines)")
    return np.array(rows, dtype=float), np.array(numbers)


def _normalized_quaternions_wxyz(path, xyzw, line_numbers):
    """Converts TUM's (qx, qy, qz, qw) rows to unit (w, x, y, z) rows; raises on a zero one."""
    norms = np.linalg.norm(xyzw, axis=1)
    bad = np.flatnonzero(norms < MIN_QUATERNION_NORM)
    if bad.size:
        raise TumError(f"{path}:{line_numbers[bad[0]]}: zero quaternion; use --position-only if "
                       f"the file carries positions only")
    return np.roll(xyzw / norms[:, None], 1, axis=1)


def read_tum(path, positions_only=False):
    """Reads a TUM file into a time-sorted evo PoseTrajectory3D.

    Args:
        path: the file.
        positions_only: read only "t x y z"; the quaternion columns may be missing or garbage and
            every orientation is the identity.
    Raises:
        TumError: missing file, no pose lines, or an unreadable line (file:line in the message).
    """
    columns = POSITION_COLUMNS if positions_only else POSE_COLUMNS
    rows, line_numbers = _read_rows(path, columns)
    order = np.argsort(rows[:, 0], kind="stable")
    rows, line_numbers = rows[order], line_numbers[order]
    if positions_only:
        quaternions = np.tile([1.0, 0.0, 0.0, 0.0], (len(rows), 1))
    else:
        quaternions = _normalized_quaternions_wxyz(path, rows[:, 4:8], line_numbers)
    return PoseTrajectory3D(positions_xyz=rows[:, 1:4], orientations_quat_wxyz=quaternions,
                            timestamps=rows[:, 0], name=str(path))


def write_tum(path, stamps, positions, quaternions_xyzw=None):
    """Writes a TUM file (identity orientations if ``quaternions_xyzw`` is None)."""
    stamps = np.asarray(stamps, dtype=float)
    positions = np.asarray(positions, dtype=float)
    if quaternions_xyzw is None:
        quaternions_xyzw = np.tile([0.0, 0.0, 0.0, 1.0], (len(stamps), 1))
    with Path(path).open("w", encoding="utf-8") as stream:
        stream.write("# timestamp x y z qx qy qz qw\n")
        for stamp, position, quaternion in zip(stamps, positions, quaternions_xyzw):
            values = " ".join(f"{value:.9f}" for value in (*position, *quaternion))
            stream.write(f"{stamp:.9f} {values}\n")
