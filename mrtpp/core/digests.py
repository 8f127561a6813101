"""Content keys: short, stable hexadecimal digests of JSON-able values (config hashes, map and run keys).

One definition, so every key is built the same way: SHA-256 of the value as JSON with sorted keys, its
first ``length`` hex digits. Changing it changes every stored key, so it is pinned by a test.
"""

from __future__ import annotations

import hashlib
import json
from typing import Any, Callable


def json_digest(value: Any, length: int = 16, default: Callable[[Any], Any] | None = None) -> str:
    """The first ``length`` hex digits of SHA-256 of ``json.dumps(value, sort_keys=True, default=default)``."""
    text = json.dumps(value, sort_keys=True, default=default)
    return hashlib.sha256(text.encode()).hexdigest()[:length]
