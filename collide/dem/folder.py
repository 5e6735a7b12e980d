"""A run's results folder: lock, scene, checkpoints, frames and series, with every guarantee.

:class:`ResultsFolder` is the one home of the folder's rules (the layout is in
:mod:`collide.dem.runner`):

- **Atomic writes.** Every file is written under a temporary name that no reader's
  pattern matches (``.frames_00002.npz.tmp``), flushed and ``fsync``-ed, then
  renamed over the old one (``os.replace``) and the folder ``fsync``-ed: a kill at
  any moment leaves the old file or the new one, never half of one. Leftover
  temporaries are removed when a writer opens the folder.
- **Checksums.** Every ``.npz`` written here holds ``_sha256``, the SHA-256 of its
  other entries (name, dtype, shape and bytes); :func:`load_npz` verifies it, so a
  truncated, empty or bit-flipped file is an error that names the file.
- **Two checkpoints.** ``checkpoint.npz`` and the one before it,
  ``checkpoint.prev.npz``. A checkpoint holds the state (every field of
  :class:`~collide.dem.simulate.State`, through ``State.as_dict`` and
  ``State(**fields)``), the time series up to it, and the scene, so ``series.npz`` and
  ``scene.json`` can be rewritten from it. If the newest is unusable (or a frames
  file it needs is), the previous one is used, with a line saying so on stderr; if
  neither is usable the folder is refused with :class:`~collide.errors.ResultsFolderError`
  naming the file and what to do.
- **One writer.** :meth:`ResultsFolder.lock` takes ``collide.lock`` with
  ``fcntl.flock`` and writes its PID into it; a second writer is refused with one
  line naming the holder. The kernel drops a dead process's ``flock``, so a lock
  file left by a crashed run is taken over, with a line saying so.
"""

from __future__ import annotations

import dataclasses
import errno
import hashlib
import io
import json
import os
import re
import sys
import time
import zipfile
from pathlib import Path

import numpy as np

from ..errors import ResultsFolderError

__all__ = ["ResultsFolder", "Checkpoint", "save_npz", "load_npz", "atomic_write", "say"]

#: the frames files, ``frames/frames_KKKKK.npz`` (temporaries start with a dot and end in .tmp)
FRAMES_RE = re.compile(r"^frames_(\d{5,})\.npz$")
CHECKPOINT, PREVIOUS = "checkpoint.npz", "checkpoint.prev.npz"
LOCK = "collide.lock"
_CHECKSUM = "_sha256"


def say(message: str) -> None:
    """One line on stderr (folder notices: a fallback, a taken-over lock)."""
    print(f"collide: note: {message}", file=sys.stderr, flush=True)


class _Corrupt(Exception):
    """A file that cannot be read as written (the reason is the message)."""


# --- atomic files ----------------------------------------------------------------------
def _fsync_dir(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def atomic_write(path, data: bytes) -> None:
    """Write ``data`` to ``path`` through ``.<name>.tmp``: fsync, rename, fsync the folder."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    _fsync_dir(path.parent)


def _digest(arrays: dict) -> str:
    h = hashlib.sha256()
    for k in sorted(arrays):
        a = np.ascontiguousarray(arrays[k])
        h.update(f"{k}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def save_npz(path, **arrays) -> None:
    """An atomic ``.npz`` with a SHA-256 of its contents (entry ``_sha256``)."""
    arrays = {k: np.asarray(v) for k, v in arrays.items()}
    buf = io.BytesIO()
    np.savez(buf, **arrays, **{_CHECKSUM: np.array(_digest(arrays))})
    atomic_write(path, buf.getvalue())


def _read_npz(path: Path) -> dict:
    if not path.exists():
        raise _Corrupt("it is missing")
    if path.stat().st_size == 0:
        raise _Corrupt("it is empty")
    try:
        with np.load(path, allow_pickle=False) as f:
            data = {k: f[k] for k in f.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
        raise _Corrupt(f"it cannot be read ({type(exc).__name__}: {exc})") from None
    stored = data.pop(_CHECKSUM, None)
    if stored is not None and str(stored) != _digest(data):
        raise _Corrupt("its checksum does not match its contents")
    return data


def load_npz(path, *, required: bool = True, what: str = "") -> dict:
    """The arrays of an ``.npz``, checksum verified (files without one load as they are).

    Raises :class:`~collide.errors.ResultsFolderError` naming the file if it is
    missing (when ``required``), empty, truncated or corrupt; ``what`` says what to do.
    """
    path = Path(path)
    try:
        return _read_npz(path)
    except _Corrupt as exc:
        if not required and not path.exists():
            return {}
        raise ResultsFolderError(f"{path} is unusable: {exc}" + (f"; {what}" if what else "")) \
            from None


def _read_json(path: Path) -> dict:
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise _Corrupt("it is missing") from None
    except (OSError, ValueError) as exc:
        raise _Corrupt(f"it is not valid JSON ({exc})") from None
    if not isinstance(data, dict):
        raise _Corrupt("it is not a JSON object")
    return data


def _finite(obj):
    """``obj`` with non-finite floats as None (JSON has no NaN)."""
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, np.ndarray):
        obj = obj.tolist()
    if isinstance(obj, dict):
        return {str(k): _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    if obj is None or isinstance(obj, (str, int, float, bool)):
        return obj
    return str(obj)


# --- the state through its dataclass fields -------------------------------------------
def _state_arrays(state) -> tuple[dict, list]:
    arrays, none = {}, []
    for k, v in state.as_dict().items():
        if v is None:
            none.append(k)
        else:
            arrays[f"state_{k}"] = np.asarray(v)
    return arrays, none


def _state_of(data: dict, none: list):
    from .simulate import State

    kw = {}
    for f in dataclasses.fields(State):
        if f.name in none:
            kw[f.name] = None
            continue
        key = f"state_{f.name}" if f"state_{f.name}" in data else f.name  # 0.1.0: no prefix
        if key not in data and f.default is not dataclasses.MISSING:
            continue  # a field newer than the checkpoint (0.1.0 has no neighbour list)
        a = data[key]
        kw[f.name] = a.item() if a.ndim == 0 else a
    return State(**kw)


@dataclasses.dataclass(frozen=True, eq=False)
class Checkpoint:
    """A checkpoint read back: the state, the series rows up to it and the bookkeeping.

    ``meta`` holds ``dt``, ``chunk`` (frames files before it belong to the run),
    ``fingerprint`` (the scene's), ``version`` and ``scene`` (the scene's JSON).
    """

    state: object
    series: np.ndarray
    meta: dict
    path: Path


def _text_array(text: str) -> np.ndarray:
    """UTF-8 bytes of ``text`` as a uint8 array (a NumPy str array takes 4 bytes a
    character: the scene in a million-sphere checkpoint's meta was 530 MB)."""
    return np.frombuffer(text.encode("utf-8"), dtype=np.uint8)


def _array_text(a: np.ndarray) -> str:
    """The text of :func:`_text_array` (or of a str array, as 0.2.0 wrote)."""
    return bytes(a).decode("utf-8") if a.dtype == np.uint8 else str(a)


class ResultsFolder:
    """One run's results folder (see the module docstring for its guarantees).

    Use as a context manager to hold the lock while writing::

        with ResultsFolder(out).lock() as rf:
            ckpt = rf.resume(fingerprint)
            ...
    """

    def __init__(self, path):
        if isinstance(path, bool) or not isinstance(path, (str, os.PathLike)) \
                or not str(os.fspath(path)).strip():
            from ..errors import InputError

            raise InputError(f"out = {path!r} is invalid: must be a non-empty path (str or "
                             "os.PathLike)")
        self.path = Path(path)
        self._fd = None
        self.chunk = 0  #: index of the next frames file

    def __repr__(self):
        return f"ResultsFolder({str(self.path)!r})"

    @property
    def frames_dir(self) -> Path:
        return self.path / "frames"

    # --- lock -------------------------------------------------------------------------
    def create(self) -> "ResultsFolder":
        """Make the folder (and ``frames/``); a path that cannot be one is refused."""
        if self.path.exists() and not self.path.is_dir():
            raise ResultsFolderError(f"out = {str(self.path)!r} is invalid: it is a file, "
                                     "must be a folder (give a new or existing folder)")
        try:
            self.frames_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ResultsFolderError(f"out = {str(self.path)!r} is invalid: cannot create it "
                                     f"({exc.strerror or exc})") from None
        if not os.access(self.path, os.W_OK | os.X_OK):
            raise ResultsFolderError(f"out = {str(self.path)!r} is invalid: it is not writable")
        return self

    def lock(self) -> "ResultsFolder":
        """Take the folder's lock (creating the folder); refuse if another process holds it."""
        import fcntl

        self.create()
        path = self.path / LOCK
        while True:
            try:
                fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as exc:
                raise ResultsFolderError(f"{path} cannot be opened ({exc.strerror or exc}): "
                                         "the results folder must be writable") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                holder = os.pread(fd, 64, 0).decode(errors="replace").split()
                os.close(fd)
                if exc.errno not in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
                    raise ResultsFolderError(f"{path} cannot be locked ({exc})") from None
                pid = holder[0] if holder else "?"
                raise ResultsFolderError(
                    f"out = {str(self.path)!r} is in use: process {pid} is writing it (lock "
                    f"{path}); wait for it to end, or use another folder") from None
            try:  # the file may have been removed by its last holder meanwhile
                same = os.fstat(fd).st_ino == os.stat(path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        old = os.pread(fd, 64, 0).decode(errors="replace").split()
        if old and old[0] != str(os.getpid()):
            say(f"took over the stale lock {path} of process {old[0]}, which no longer holds it")
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        os.fsync(fd)
        self._fd = fd
        for tmp in list(self.path.glob(".*.tmp")) + list(self.frames_dir.glob(".*.tmp")):
            tmp.unlink(missing_ok=True)  # a kill mid-write left it; its target is intact
        return self

    def unlock(self) -> None:
        if self._fd is None:
            return
        try:
            os.unlink(self.path / LOCK)
        except OSError:
            pass
        os.close(self._fd)
        self._fd = None

    def __enter__(self):
        if self._fd is None:
            self.lock()
        return self

    def __exit__(self, *exc):
        self.unlock()

    # --- plain files ----------------------------------------------------------------
    def write_json(self, name: str, data) -> Path:
        path = self.path / name
        atomic_write(path, json.dumps(data, indent=1, allow_nan=False).encode())
        return path

    def start(self, scene_record: dict, version: dict) -> None:
        """A fresh run: scene.json and version.json (the parameters that make the run).

        A folder with results (frames, series) but no checkpoint was killed before its
        first checkpoint (or lost both): if its ``scene.json`` is of the same scene the run
        starts again from t = 0, saying so (the results are recomputed, bit for bit);
        otherwise it is refused, not overwritten.
        """
        if self.frames_files() or (self.path / "series.npz").exists():
            try:
                same = _read_json(self.path / "scene.json").get("fingerprint") \
                    == scene_record["fingerprint"]
            except _Corrupt:
                same = False
            if not same:
                raise ResultsFolderError(
                    f"{self.path / CHECKPOINT} is missing (and {PREVIOUS} too) but {self.path} "
                    "holds results (frames/, series.npz) of another or unknown scene: move the "
                    "folder away (or delete it) to start the run afresh")
            say(f"{self.path} holds results but no checkpoint: the run starts again from "
                "t = 0 (its frames and series are recomputed)")
            for _, p in self.frames_files():
                p.unlink()
            (self.path / "series.npz").unlink(missing_ok=True)
        self.write_json("scene.json", scene_record)
        self.write_json("version.json", version)

    # --- frames and series --------------------------------------------------------------
    def frames_path(self, chunk: int) -> Path:
        return self.frames_dir / f"frames_{chunk:05d}.npz"

    def frames_files(self) -> list[tuple[int, Path]]:
        """``(k, path)`` of every frames file, in order (only names matching frames_KKKKK.npz)."""
        out = []
        if self.frames_dir.is_dir():
            for p in self.frames_dir.iterdir():
                m = FRAMES_RE.match(p.name)
                if m:
                    out.append((int(m.group(1)), p))
        return sorted(out)

    def write_frames(self, chunk: int, frames: list) -> None:
        """Frames ``(t, positions, velocities, spins)`` as ``frames/frames_<chunk>.npz``."""
        save_npz(self.frames_path(chunk), times=np.array([f[0] for f in frames]),
                 positions=np.array([f[1] for f in frames]),
                 velocities=np.array([f[2] for f in frames]),
                 spins=np.array([f[3] for f in frames]))

    def write_series(self, names, rows: np.ndarray) -> None:
        save_npz(self.path / "series.npz", **{k: rows[:, i] for i, k in enumerate(names)})

    # --- checkpoints ----------------------------------------------------------------
    def save(self, state, frames: list, names, rows: np.ndarray, meta: dict) -> None:
        """The frames since the last save, the series and a checkpoint, in that order.

        The frames file's index advances only once the checkpoint that counts it is
        written, so a save interrupted at any point can simply be repeated.
        """
        chunk = self.chunk + (1 if frames else 0)
        if frames:
            self.write_frames(self.chunk, frames)
        self.write_series(names, rows)
        self.write_checkpoint(state, rows, dict(meta, chunk=chunk))
        self.chunk = chunk

    def write_checkpoint(self, state, series: np.ndarray, meta: dict) -> None:
        """The state, the series up to it and ``meta``; the previous checkpoint is kept."""
        arrays, none = _state_arrays(state)
        meta = dict(meta, none_fields=none)
        # the old key names (step, time) stay readable by np.load for a quick look
        data = dict(arrays, step=np.asarray(state.step), time=np.asarray(state.time),
                    series=np.asarray(series, dtype=np.float64),
                    meta=_text_array(json.dumps(meta, allow_nan=False)))
        buf = io.BytesIO()
        np.savez(buf, **data, **{_CHECKSUM: np.array(_digest(data))})
        path = self.path / CHECKPOINT
        tmp = path.with_name(f".{CHECKPOINT}.tmp")
        with open(tmp, "wb") as f:
            f.write(buf.getvalue())
            f.flush()
            os.fsync(f.fileno())
        if path.exists():
            os.replace(path, self.path / PREVIOUS)
        os.replace(tmp, path)
        _fsync_dir(self.path)

    def has_checkpoint(self) -> bool:
        return (self.path / CHECKPOINT).exists() or (self.path / PREVIOUS).exists()

    def _read_checkpoint(self, path: Path) -> Checkpoint:
        data = _read_npz(path)
        try:
            meta = json.loads(_array_text(data["meta"]))
            state = _state_of(data, meta.get("none_fields", []))
            if "series" in data:
                series = np.asarray(data["series"], dtype=np.float64)
            else:  # a checkpoint of collide 0.1.0: its series lives in series.npz only
                old = _read_npz(self.path / "series.npz")
                series = np.column_stack([old[k] for k in old])[: int(meta["n_series"])]
                if series.shape[0] != int(meta["n_series"]):
                    raise _Corrupt(f"series.npz holds {series.shape[0]} rows, the checkpoint "
                                   f"{meta['n_series']}")
                meta.setdefault("scene", str(data["scene"]))
            chunk = int(meta["chunk"])
            float(meta["dt"])
            meta["fingerprint"]
        except _Corrupt as exc:
            raise _Corrupt(f"the series.npz it needs is unusable: {exc}") from None
        except (KeyError, ValueError, TypeError) as exc:
            raise _Corrupt(f"it is not a checkpoint of this collide ({type(exc).__name__}: "
                           f"{exc})") from None
        bad = {k: v for k, v in state.as_dict().items()
               if isinstance(v, (np.ndarray, float)) and not np.all(np.isfinite(v))
               and not (k == "list_skin" and not state.has_list)}  # NaN: no list carried
        if bad or not np.all(np.isfinite(series)):
            raise _Corrupt(f"it holds non-finite values ({', '.join(bad) or 'series'})")
        missing = [self.frames_path(k) for k in range(chunk)
                   if not self.frames_path(k).exists()]
        if missing:
            raise _Corrupt(f"the frames file {missing[0]} it needs is missing")
        for k in range(chunk):
            try:
                _read_npz(self.frames_path(k))
            except _Corrupt as exc:
                raise _Corrupt(f"the frames file {self.frames_path(k)} it needs is unusable: "
                               f"{exc}") from None
        return Checkpoint(state=state, series=series, meta=meta, path=path)

    def load_checkpoint(self, *, quiet: bool = False) -> Checkpoint:
        """The newest usable checkpoint (falling back to the previous one, saying so)."""
        reasons = []
        for name in (CHECKPOINT, PREVIOUS):
            path = self.path / name
            if not path.exists():
                reasons.append(f"{path} is missing")
                continue
            try:
                ck = self._read_checkpoint(path)
            except _Corrupt as exc:
                reasons.append(f"{path} is unusable: {exc}")
                continue
            if reasons and not quiet:
                say(f"{reasons[0]}; resuming from {path} (t = {ck.state.time:.6g} s) instead")
            return ck
        raise ResultsFolderError(
            f"{reasons[0]}; {reasons[1]}: no usable checkpoint in {self.path}; move the "
            "folder away (or delete it) to start the run afresh")

    def resume(self, fingerprint: str) -> Checkpoint:
        """The checkpoint to continue from, for a run of the scene with ``fingerprint``.

        Restores ``scene.json`` and ``series.npz`` from it when they are missing or
        unusable (saying so); refuses a checkpoint of another scene.
        """
        ck = self.load_checkpoint()
        if ck.meta["fingerprint"] != fingerprint:
            raise ResultsFolderError(
                f"out = {str(self.path)!r} is invalid: it holds a run of a different scene "
                f"(see {self.path / 'scene.json'}); must be the same scene to resume, or use "
                "another folder")
        self.chunk = int(ck.meta["chunk"])
        for k, path in self.frames_files():  # written after the checkpoint: recomputed
            if k >= self.chunk:
                path.unlink()
        scene_path = self.path / "scene.json"
        try:
            stored = _read_json(scene_path)
            if stored.get("fingerprint") != fingerprint:
                raise _Corrupt("it describes another scene than the checkpoint")
        except _Corrupt as exc:
            say(f"{scene_path} is unusable ({exc}); rewritten from {ck.path.name}")
            self.write_json("scene.json", {"fingerprint": fingerprint,
                                           "scene": json.loads(ck.meta["scene"])})
        return ck

    # --- failures ----------------------------------------------------------------------
    def write_failure(self, exc, checkpoint_time: float | None) -> Path:
        """``failure.json``: what failed, when (wall clock and simulated), the message."""
        failure = _finite(dict(getattr(exc, "failure", None) or {}))
        state = getattr(exc, "state", None)
        record = {
            "error": type(exc).__name__, "message": str(exc),
            "time": failure.get("time", getattr(state, "time", None)),
            "step": failure.get("step", getattr(state, "step", None)),
            "wall_clock": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "last_checkpoint_time": checkpoint_time, "failure": failure,
        }
        record = _finite(record)
        path = self.write_json("failure.json", record)
        if state is not None:
            arrays, _ = _state_arrays(state)
            save_npz(self.path / "failed_state.npz", step=state.step, time=state.time,
                     **{k.removeprefix("state_"): v for k, v in arrays.items()
                        if k not in ("state_step", "state_time")})
        return path
