"""Checkpoints of chunked runs: a manifest and one atomically written file per chunk.

Layout of a run folder::

    manifest.json          the run's parameters (a different run is refused)
    chunks/chunk_00000.npz one file per finished chunk, with a SHA-256 of its arrays

A chunk file is written to a temporary name, flushed to disk and renamed, so a
killed run leaves either a complete chunk or none; a truncated or corrupt file
fails its checksum and is recomputed.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["ChunkStore", "ManifestMismatch"]


class ManifestMismatch(ValueError):
    """The folder holds a different run."""


def _digest(arrays: dict) -> str:
    h = hashlib.sha256()
    for k in sorted(arrays):
        a = np.ascontiguousarray(arrays[k])
        h.update(k.encode())
        h.update(str(a.dtype).encode())
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _write_atomic(path: Path, write) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


class ChunkStore:
    """Finished chunks of one run in ``folder`` (created if needed)."""

    def __init__(self, folder, manifest: dict):
        self.folder = Path(folder)
        self.chunks = self.folder / "chunks"
        try:
            self.chunks.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise ValueError(f"cannot create checkpoint folder {self.folder}: {e.strerror}") from None
        self.manifest = json.loads(json.dumps(manifest))  # normalised (tuples -> lists)
        path = self.folder / "manifest.json"
        if path.exists():
            try:
                old = json.loads(path.read_text())
            except (OSError, ValueError):
                raise ManifestMismatch(f"{path} is unreadable; remove it or choose another --out") from None
            if old != self.manifest:
                keys = sorted(k for k in set(old) | set(self.manifest) if old.get(k) != self.manifest.get(k))
                diff = "; ".join(f"{k}: folder has {old.get(k)!r}, this run has {self.manifest.get(k)!r}" for k in keys)
                raise ManifestMismatch(f"{self.folder} holds a different run ({diff}); "
                                       "use another --out or remove the folder")
        else:
            _write_atomic(path, lambda f: f.write((json.dumps(self.manifest, indent=2) + "\n").encode()))
        self.recomputed: list[int] = []
        # a killed run may leave the temporary file of the chunk it was writing
        for tmp in self.chunks.glob(".chunk_*.tmp"):
            tmp.unlink(missing_ok=True)

    def path(self, c: int) -> Path:
        return self.chunks / f"chunk_{c:05d}.npz"

    def load(self, c: int):
        """The arrays of chunk c, or None if it is missing or corrupt (a corrupt file is removed)."""
        p = self.path(c)
        if not p.exists():
            return None
        try:
            with np.load(p, allow_pickle=False) as z:
                data = {k: z[k] for k in z.files if k != "sha256"}
                digest = str(z["sha256"])
            if digest != _digest(data):
                raise ValueError("checksum mismatch")
        except Exception:  # any failure to read it back means the file is not a good chunk
            p.unlink(missing_ok=True)
            self.recomputed.append(c)
            return None
        return data

    def save(self, c: int, data: dict) -> None:
        arrays = {k: np.asarray(v) for k, v in data.items()}
        _write_atomic(self.path(c), lambda f: np.savez(f, sha256=np.array(_digest(arrays)), **arrays))
