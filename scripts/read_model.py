#!/usr/bin/env python3
"""Reads an aam25d model file with numpy and the standard library only (docs/model-format.md)."""
import json
import struct
import sys
import zlib

import numpy as np

DTYPES = {1: "<f8", 2: "<f4", 3: "<i4", 4: "u1", 5: "u1"}


def read_model(path):
    data = open(path, "rb").read()
    if len(data) < 32 or data[:8] != b"AAM25DMF":
        raise ValueError(f"{path}: not an aam25d model file")
    major, minor, count, payload_bytes, crc, _ = struct.unpack_from("<HHIQII", data, 8)
    if major != 1:
        raise ValueError(f"{path}: format {major}.{minor} not supported")
    if payload_bytes != len(data) - 32:
        raise ValueError(f"{path}: truncated")
    if zlib.crc32(data[32:]) != crc:
        raise ValueError(f"{path}: checksum mismatch")
    pos, records = 32, {}
    for _ in range(count):
        (name_len,) = struct.unpack_from("<H", data, pos)
        name = data[pos + 2 : pos + 2 + name_len].decode("ascii")
        pos += 2 + name_len
        dtype, ndim = struct.unpack_from("<BB", data, pos)
        pos += 2
        dims = struct.unpack_from("<" + "Q" * ndim, data, pos)
        pos += 8 * ndim
        arr = np.frombuffer(data, DTYPES[dtype], int(np.prod(dims)), pos)
        pos += arr.nbytes
        records[name] = arr.tobytes().decode("utf-8") if dtype == 5 else arr.reshape(dims)
    records["meta"] = json.loads(records["meta"])
    return records


if __name__ == "__main__":
    model = read_model(sys.argv[1])
    for name, value in model.items():
        print(name, value if name == "meta" else getattr(value, "shape", value))
