"""File names of the outputs a grid or study writes: ``<folder>/<its name, made safe><what>``.

A grid's name carries its settings (``bench-T500R50-limit0.002s``, a map file's stem, radii, budgets,
discounts), so it may hold dots, spaces, path separators or any other character a setting can produce.
:func:`output_path` is the one place such a name becomes a file name: the suffix is appended to the
whole name (never ``Path.with_suffix``, which would cut ``limit0.002s`` at its dot), and
:func:`safe_file_name` encodes every other character, so the name is one file name on any system and
two different names never give the same file.
"""

from __future__ import annotations

import hashlib
import re
from pathlib import Path

KEPT = re.compile(r"[A-Za-z0-9._+-]")
"""Characters a file name keeps as they are; every other one is written as ``%XX`` (its UTF-8 bytes)."""
WHAT = re.compile(r"[A-Za-z0-9._+-]*")
MAX_NAME_BYTES = 200
"""Longest safe name before a suffix; file systems allow 255 bytes, the rest is for ``what``."""


def safe_file_name(name: str) -> str:
    """``name`` as one file name: ``%XX`` for ``%`` and every character outside ``A-Z a-z 0-9 . _ + -``.

    The encoding is one to one (``%`` itself is encoded), so different names stay different. A leading
    ``.`` or ``-`` is encoded too (no hidden files, nothing a command reads as an option). A name longer
    than :data:`MAX_NAME_BYTES` is cut and ends with a digest of the whole name.

    Raises
    ------
    ValueError
        ``name`` is empty.
    """
    if not name:
        raise ValueError("an output needs a non-empty name")
    encoded = []
    for position, char in enumerate(name):
        if KEPT.fullmatch(char) and not (position == 0 and char in ".-"):
            encoded.append(char)
        else:
            encoded.append("".join(f"%{byte:02X}" for byte in char.encode("utf-8")))
    safe = "".join(encoded)
    if len(safe) > MAX_NAME_BYTES:
        digest = hashlib.sha256(name.encode("utf-8")).hexdigest()[:12]
        head = safe[:MAX_NAME_BYTES - len(digest) - 1]
        head = head[:head.rindex("%")] if "%" in head[-2:] else head  # never cut an %XX in two
        safe = f"{head}-{digest}"
    return safe


def output_path(folder: str | Path, name: str, what: str) -> Path:
    """The file of output ``what`` (``.csv``, ``-tradeoff.png``, ``-vs-paper.md``) of grid or study ``name``.

    ``what`` is appended to the whole of :func:`safe_file_name` of ``name``; it is written by the code,
    not by a setting, and must itself be safe.

    Raises
    ------
    ValueError
        ``name`` is empty, or ``what`` holds a character :func:`safe_file_name` would encode.
    """
    if not WHAT.fullmatch(what):
        raise ValueError(f"output suffix {what!r}: only A-Z a-z 0-9 . _ + - are allowed")
    return Path(folder) / f"{safe_file_name(name)}{what}"
