"""Read the tensors of a PyTorch checkpoint without PyTorch and without running code from the file.

A PyTorch (Lightning) checkpoint is a zip holding ``<prefix>/data.pkl``, a pickle of nested dicts, and
``<prefix>/data/<key>``, the raw little-endian storages of its tensors. A pickle can name any Python
callable and have it called while loading, so an ordinary ``pickle.load`` of someone else's file runs
their code. :func:`read_checkpoint` unpickles with an allow-list instead: ``collections.OrderedDict``,
the tensor rebuild function ``torch._utils._rebuild_tensor_v2`` (replaced by our own, which only
views a storage) and the typed storage names (replaced by NumPy dtypes). Any other global in the
pickle is refused with an :class:`~mrtpp.core.errors.InputError` before anything is called.
"""

from __future__ import annotations

import os
import pickle
import zipfile
from collections import OrderedDict
from pathlib import Path

import numpy as np

from mrtpp.core.errors import InputError

STORAGE_DTYPES = {
    "FloatStorage": np.float32,
    "DoubleStorage": np.float64,
    "HalfStorage": np.float16,
    "LongStorage": np.int64,
    "IntStorage": np.int32,
    "ShortStorage": np.int16,
    "CharStorage": np.int8,
    "ByteStorage": np.uint8,
    "BoolStorage": np.bool_,
}
"""PyTorch typed-storage names and the NumPy dtype of their elements."""


class _StorageType:
    """Stands for a ``torch.<Name>Storage`` global: only its element dtype is kept."""

    def __init__(self, name: str) -> None:
        self.dtype = np.dtype(STORAGE_DTYPES[name])


def _rebuild_tensor(storage, storage_offset, size, stride, requires_grad=False, backward_hooks=None,
                    metadata=None):
    """A copy of the strided view ``(offset, size, stride)`` (in elements) of a storage array."""
    itemsize = storage.dtype.itemsize
    if len(size) == 0:
        return storage[storage_offset].copy()
    view = np.lib.stride_tricks.as_strided(
        storage[storage_offset:], shape=tuple(size), strides=tuple(s * itemsize for s in stride),
        writeable=False,
    )
    return np.array(view)


class _TensorOnlyUnpickler(pickle.Unpickler):
    """An unpickler that rebuilds tensors as NumPy arrays and refuses every other global."""

    def __init__(self, handle, archive: zipfile.ZipFile, prefix: str, source: str) -> None:
        super().__init__(handle)
        self._archive = archive
        self._prefix = prefix
        self._source = source

    def find_class(self, module: str, name: str):
        if (module, name) == ("collections", "OrderedDict"):
            return OrderedDict
        if (module, name) == ("torch._utils", "_rebuild_tensor_v2"):
            return _rebuild_tensor
        if module == "torch" and name in STORAGE_DTYPES:
            return _StorageType(name)
        raise InputError(f"{self._source}: refuses to load '{module}.{name}' (only tensors are read)")

    def persistent_load(self, pid):
        if not (isinstance(pid, tuple) and len(pid) >= 5 and pid[0] == "storage"
                and isinstance(pid[1], _StorageType)):
            raise InputError(f"{self._source}: unsupported persistent id {pid!r:.60}")
        storage_type, key = pid[1], str(pid[2])
        try:
            raw = self._archive.read(f"{self._prefix}/data/{key}")
        except KeyError:
            raise InputError(f"{self._source}: storage '{key}' is missing from the archive") from None
        return np.frombuffer(raw, dtype=storage_type.dtype.newbyteorder("<"))


def read_checkpoint(path: str | os.PathLike) -> dict:
    """The unpickled top-level object of a PyTorch zip checkpoint, tensors as NumPy arrays.

    Parameters
    ----------
    path : a ``.ckpt`` / ``.pt`` file written by ``torch.save`` (zip format, PyTorch 1.6 or later).

    Raises
    ------
    InputError
        When the file is not a zip checkpoint or its pickle names anything but the allowed globals.
    """
    source = Path(path).name
    try:
        archive = zipfile.ZipFile(path)
    except (OSError, zipfile.BadZipFile) as err:
        raise InputError(f"{source}: not a PyTorch zip checkpoint ({err})") from None
    with archive:
        pickles = [name for name in archive.namelist() if name.endswith("/data.pkl")]
        if len(pickles) != 1:
            raise InputError(f"{source}: expected one '<prefix>/data.pkl' in the archive, found {len(pickles)}")
        prefix = pickles[0][: -len("/data.pkl")]
        with archive.open(pickles[0]) as handle:
            try:
                return _TensorOnlyUnpickler(handle, archive, prefix, source).load()
            except (pickle.UnpicklingError, EOFError, TypeError, ValueError) as err:
                if isinstance(err, InputError):
                    raise
                raise InputError(f"{source}: unreadable pickle ({err})") from None
