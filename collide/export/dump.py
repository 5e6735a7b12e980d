"""Read LAMMPS text dumps back into plain arrays (and into collide's observables).

A dump written by :func:`collide.export.lammps` holds, at every output time, the free
spheres sorted by id with columns ``id type radius mass x y vx vy omegaz`` and a
``TIME`` item. :func:`read_lammps_dump` reads any ``dump custom`` text file whose
frames hold the same atoms; the arrays are those our DEM records
(positions (T, n, 2), velocities (T, n, 2), spins (T, n)), so every observable of
:mod:`collide.dem` that takes plain arrays applies unchanged.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

from .. import _validate as check
from ..errors import InputError

import numpy as np

__all__ = ["LammpsDump", "read_lammps_dump"]


@dataclass(frozen=True)
class LammpsDump:
    """Frames of a LAMMPS dump.

    Attributes
    ----------
    times : ndarray, shape (T,)
        Simulated times [s] (``TIME`` item, else step x ``dt``).
    steps : ndarray of int, shape (T,)
    ids : ndarray of int, shape (n,)
        LAMMPS atom ids (1-based; for our decks, scene index + 1).
    columns : dict of str -> ndarray, shape (T, n)
        Every dumped column, by its LAMMPS name.
    box : ndarray, shape (T, 3, 2)
        Box bounds per frame [m].
    scene : Scene or None
        The exported scene, when ``scene.json`` lies beside the dump.
    """

    times: np.ndarray
    steps: np.ndarray
    ids: np.ndarray
    columns: dict
    box: np.ndarray
    scene: object = None

    def _xy(self, a, b):
        return np.stack([self.columns[a], self.columns[b]], axis=-1)

    @property
    def positions(self) -> np.ndarray:
        """(T, n, 2) centres [m] (x wrapped into the periodic box)."""
        return self._xy("x", "y")

    @property
    def velocities(self) -> np.ndarray:
        """(T, n, 2) [m/s]."""
        return self._xy("vx", "vy")

    @property
    def spins(self) -> np.ndarray:
        """(T, n) angular velocity about z [1/s]."""
        return self.columns["omegaz"]

    @property
    def radii(self) -> np.ndarray:
        """(n,) radii [m] of the first frame."""
        return self.columns["radius"][0]

    @property
    def types(self) -> np.ndarray:
        return self.columns["type"][0].astype(int)


def _frames(text):
    items = text.split("ITEM: ")
    frame = {}
    for item in items[1:]:
        head, _, body = item.partition("\n")
        key = head.split()[0]
        if key in frame:  # an item seen twice starts the next frame
            yield frame
            frame = {}
        frame[key] = (head, body)
    if frame:
        yield frame


def read_lammps_dump(path, dt: float | None = None) -> LammpsDump:
    """Read a text ``dump custom`` file (or the dump in an export folder).

    Parameters
    ----------
    path : path
        The dump file, or a folder written by :func:`collide.export.lammps`
        (reads ``traj.lammpstrj``, and ``scene.json`` and ``export.json`` beside it).
    dt : float, optional
        Step [s] for dumps without a ``TIME`` item (default: ``export.json``'s).

    Returns
    -------
    LammpsDump
        Frames sorted by id; a frame whose atoms differ from the first is an error.
    """
    path = Path(path)
    if path.is_dir():
        path = path / "traj.lammpstrj"
    if not path.is_file():
        raise InputError(f"path = {str(path)!r} is invalid: no such dump file")
    folder = path.parent
    meta = {}
    if (folder / "export.json").is_file():
        try:
            meta = json.loads((folder / "export.json").read_text())
        except ValueError as exc:
            raise InputError(f"{folder / 'export.json'} is invalid JSON ({exc}): rewrite it "
                             "with `collide export lammps`") from None
    if dt is not None:
        dt = check.positive("dt", check.number("dt", dt))
    dt = meta.get("dt") if dt is None else dt

    times, steps, boxes, cols, ids, names = [], [], [], [], None, None
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path} cannot be read as a text dump ({exc})") from None
    for k, fr in enumerate(_frames(text)):
        try:
            step = int(fr["TIMESTEP"][1].split()[0])
            if "TIME" in fr:
                t = float(fr["TIME"][1].split()[0])
            elif dt is not None:
                t = step * dt
            else:
                raise InputError(f"dt = None is invalid for {path}: the dump has no TIME item")
            head, body = fr["ATOMS"]
            fr_names = head.split()[1:]
            data = np.loadtxt(body.splitlines(), ndmin=2) if body.strip() \
                else np.zeros((0, len(fr_names)))
            if data.shape[1] != len(fr_names):
                raise ValueError(f"{data.shape[1]} columns, the header names {len(fr_names)}")
            bb = np.loadtxt(fr["BOX"][1].splitlines()[:3], ndmin=2)[:, :2]
            order = np.argsort(data[:, fr_names.index("id")], kind="stable")
        except (KeyError, IndexError, ValueError) as exc:
            if isinstance(exc, InputError):
                raise
            raise InputError(f"{path} is not a readable LAMMPS dump: frame {k} is malformed "
                             f"({type(exc).__name__}: {exc})") from None
        data = data[order]
        fr_ids = data[:, fr_names.index("id")].astype(np.int64)
        if ids is None:
            ids, names = fr_ids, fr_names
        elif fr_names != names or not np.array_equal(fr_ids, ids):
            raise InputError(f"path = {str(path)!r} is invalid: frame at step {step} holds "
                             "other atoms or columns than the first (lost atoms?)")
        if not (np.isfinite(data).all() and np.isfinite(bb).all() and math.isfinite(t)):
            raise InputError(f"path = {str(path)!r} is invalid: frame at step {step} holds "
                             "non-finite values (the LAMMPS run went unstable)")
        if steps and step <= steps[-1]:
            raise InputError(f"path = {str(path)!r} is invalid: frame at step {step} follows "
                             f"step {steps[-1]} (a duplicated or out-of-order frame; was the "
                             "dump appended to by a second run?)")
        times.append(t)
        steps.append(step)
        boxes.append(bb)
        cols.append(data)
    if ids is None:
        raise InputError(f"path = {str(path)!r} is invalid: it holds no frame")
    stack = np.stack(cols)  # (T, n, c)
    columns = {name: stack[:, :, k] for k, name in enumerate(names)}
    scene = None
    if (folder / "scene.json").is_file():
        from ..dem.scene import scene_from_dict

        try:
            data = json.loads((folder / "scene.json").read_text())
            scene = scene_from_dict(data["scene"] if "scene" in data else data)
        except (ValueError, KeyError, TypeError) as exc:
            raise InputError(f"{folder / 'scene.json'} is unusable ({type(exc).__name__}: "
                             f"{exc}): rewrite it with `collide export lammps`") from None
    return LammpsDump(times=np.asarray(times), steps=np.asarray(steps), ids=ids,
                      columns=columns, box=np.stack(boxes), scene=scene)
