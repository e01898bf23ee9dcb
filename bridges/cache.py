"""On-disk cache of modal bases keyed by a hash of the full bridge definition.

A repeated run with the same definition reuses the stored basis; any changed field (or a new
builder version) gives a new key, so a stale basis is never returned. The folder is
``$TRAINMBS_CACHE`` or ``~/.cache/trainmbs``; ``cache=False`` bypasses it. An entry that cannot be
read back intact (truncated, empty, damaged: every zip member's CRC is checked) is a miss and is
rebuilt; entries are written to a temporary file in the same folder and renamed, so a reader never
sees a half-written one.
"""
from __future__ import annotations

import hashlib
import json
import io
import os
import struct
import zipfile
import zlib
from pathlib import Path
from typing import Callable

from .definition import BridgeDefinition
from .modal_basis import FORMAT_VERSION, ModalBasis
from .base.schema import to_mapping

#: bump when a model builder changes its results for the same definition
BUILDER_VERSION = 2


def cache_dir() -> Path:
    """Folder holding cached modal bases."""
    return Path(os.environ.get("TRAINMBS_CACHE", Path.home() / ".cache" / "trainmbs")) / "modes"


def definition_key(defn: BridgeDefinition) -> str:
    """SHA-256 over the canonical JSON of every field of the definition plus format versions."""
    payload = {"definition": to_mapping(defn), "builder": BUILDER_VERSION, "format": FORMAT_VERSION}
    text = json.dumps(payload, sort_keys=True, default=repr, allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()


def cached(defn: BridgeDefinition, build: Callable[[BridgeDefinition], ModalBasis],
           use_cache: bool = True) -> tuple[ModalBasis, bool]:
    """The basis for ``defn`` and whether it came from the cache."""
    key = definition_key(defn)
    path = cache_dir() / f"{key}.npz"
    if use_cache and path.exists():
        basis = _read(path)
        if basis is not None and basis.key == key:
            return basis, True
    basis = build(defn)
    basis = ModalBasis(**{**basis.__dict__, "key": key})
    if use_cache:
        _write_atomic(path, basis.to_bytes())
    return basis, False


#: what a damaged .npz raises while it is checked and parsed (zip structure, deflate stream,
#: headers, numpy's array header, our JSON metadata)
_DAMAGED = (OSError, EOFError, ValueError, KeyError, NotImplementedError, zipfile.BadZipFile, zlib.error,
            struct.error)


def _read(path: Path) -> ModalBasis | None:
    """The basis stored at ``path``, or None when the entry is unreadable, damaged or of another
    format (all zip members' CRCs are checked before parsing)."""
    try:
        data = path.read_bytes()
        if zipfile.ZipFile(io.BytesIO(data)).testzip() is not None:
            return None
        return ModalBasis.from_bytes(data)
    except _DAMAGED:
        return None


def _write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    try:
        with tmp.open("wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
