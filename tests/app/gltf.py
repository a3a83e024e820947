"""Reading a glTF binary in tests: its JSON document and its binary chunk, checking the
container (magic, version, total length, chunk types, 4-byte alignment) on the way."""

from __future__ import annotations

import json
import struct
from typing import Any


def glb_parts(data: bytes) -> tuple[dict[str, Any], bytes]:
    """The JSON document and the BIN chunk of the GLB ``data``."""
    magic, version, total = struct.unpack_from("<4sII", data, 0)
    assert (magic, version, total) == (b"glTF", 2, len(data))
    n_js, kind = struct.unpack_from("<I4s", data, 12)
    assert kind == b"JSON" and n_js % 4 == 0
    doc = json.loads(data[20 : 20 + n_js])
    n_bin, kind = struct.unpack_from("<I4s", data, 20 + n_js)
    assert kind == b"BIN\0"
    return doc, data[28 + n_js : 28 + n_js + n_bin]
