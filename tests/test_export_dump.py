"""Reading LAMMPS text dumps (collide.export.read_lammps_dump), on hand-written files."""

import numpy as np
import pytest

from collide.export import read_lammps_dump


def frame(step, rows, time=None, cols="id type radius mass x y vx vy omegaz"):
    head = f"ITEM: TIME\n{time}\n" if time is not None else ""
    body = "\n".join(" ".join(str(v) for v in r) for r in rows)
    return (f"{head}ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(rows)}\n"
            "ITEM: BOX BOUNDS pp mm pp\n0 10\n-0.5 3.25\n-0.1 0.1\n"
            f"ITEM: ATOMS {cols}\n{body}\n")


ROWS0 = [(2, 1, 0.05, 1.0, 0.3, 0.2, 0.0, -1.0, 5.0), (1, 2, 0.04, 0.5, 1.5, 0.1, 2.0, 0.0, 0.0)]
ROWS1 = [(1, 2, 0.04, 0.5, 1.7, 0.1, 2.0, 0.5, 1.0), (2, 1, 0.05, 1.0, 0.3, 0.1, 0.0, -1.5, 4.0)]


def test_frames_sorted_by_id_with_time(tmp_path):
    p = tmp_path / "a.dump"
    p.write_text(frame(0, ROWS0, time=0.0) + frame(100, ROWS1, time=0.25))
    d = read_lammps_dump(p)
    np.testing.assert_array_equal(d.times, [0.0, 0.25])
    np.testing.assert_array_equal(d.steps, [0, 100])
    np.testing.assert_array_equal(d.ids, [1, 2])
    np.testing.assert_array_equal(d.positions[0], [[1.5, 0.1], [0.3, 0.2]])
    np.testing.assert_array_equal(d.velocities[1], [[2.0, 0.5], [0.0, -1.5]])
    np.testing.assert_array_equal(d.spins[:, 1], [5.0, 4.0])
    np.testing.assert_array_equal(d.radii, [0.04, 0.05])
    np.testing.assert_array_equal(d.types, [2, 1])
    np.testing.assert_array_equal(d.box[1], [[0, 10], [-0.5, 3.25], [-0.1, 0.1]])


def test_time_from_step_and_dt(tmp_path):
    p = tmp_path / "b.dump"
    p.write_text(frame(0, ROWS0) + frame(40, ROWS1))
    np.testing.assert_allclose(read_lammps_dump(p, dt=1e-3).times, [0.0, 0.04])
    with pytest.raises(ValueError, match="dt"):
        read_lammps_dump(p)


def test_changed_atoms_are_an_error(tmp_path):
    p = tmp_path / "c.dump"
    p.write_text(frame(0, ROWS0, time=0.0) + frame(10, ROWS1[:1], time=0.1))
    with pytest.raises(ValueError, match="other atoms"):
        read_lammps_dump(p)


def test_missing_file(tmp_path):
    with pytest.raises(ValueError, match="path"):
        read_lammps_dump(tmp_path / "nothing.dump")
