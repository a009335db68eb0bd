# SPDX-License-Identifier: GPL-3.0-or-later
"""Minimal PLY reader for bench/run's pictures: the files primrecon writes (binary little-endian or
ascii, fixed-size vertex properties, triangle faces as `list uchar int`, edges as two ints).
Returns numpy arrays; no dependency beyond numpy."""
import numpy as np

_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
          "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
          "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}


def read_ply(path):
    """{"vertex": {prop: array}, "face": (F,3) int array or None, "edge": (E,2) int array or None}."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0:
        raise ValueError(f"{path}: not a PLY file")
    body = data.index(b"\n", end) + 1
    header = data[:body].decode("ascii", "replace").splitlines()
    fmt, elements = None, []
    for line in header:
        tok = line.split()
        if not tok:
            continue
        if tok[0] == "format":
            fmt = tok[1]
        elif tok[0] == "element":
            elements.append({"name": tok[1], "count": int(tok[2]), "props": []})
        elif tok[0] == "property":
            if tok[1] == "list":
                elements[-1]["props"].append((tok[4], "list", _TYPES[tok[2]], _TYPES[tok[3]]))
            else:
                elements[-1]["props"].append((tok[2], _TYPES[tok[1]]))
    out = {"vertex": {}, "face": None, "edge": None}
    if fmt == "ascii":
        rows = data[body:].decode("ascii").split("\n")
        pos = 0
        for el in elements:
            lines = [r for r in rows[pos:pos + el["count"]]]
            pos += el["count"]
            if el["name"] == "face":
                out["face"] = np.array([[int(v) for v in r.split()[1:4]] for r in lines], dtype=np.int64).reshape(-1, 3)
            else:
                arr = np.array([[float(v) for v in r.split()] for r in lines]).reshape(el["count"], -1)
                cols = {p[0]: arr[:, k] for k, p in enumerate(el["props"])}
                if el["name"] == "vertex":
                    out["vertex"] = cols
                elif el["name"] == "edge":
                    out["edge"] = np.stack([cols["vertex1"], cols["vertex2"]], 1).astype(np.int64)
        return out
    if fmt != "binary_little_endian":
        raise ValueError(f"{path}: unsupported PLY format {fmt}")
    pos = body
    for el in elements:
        lists = [p for p in el["props"] if p[1] == "list"]
        if lists:
            # Triangles only: list count 3, then the fixed-size properties after it.
            (_, _, ctype, itype), = lists
            fields = []
            for p in el["props"]:
                if p[1] == "list":
                    fields += [("n", "<" + ctype), ("v", "<" + itype, (3,))]
                else:
                    fields.append((p[0], "<" + p[1]))
            arr = np.frombuffer(data, dtype=np.dtype(fields), count=el["count"], offset=pos)
            if el["count"] and not np.all(arr["n"] == 3):
                raise ValueError(f"{path}: non-triangle faces")
            pos += arr.nbytes
            if el["name"] == "face":
                out["face"] = arr["v"].astype(np.int64)
            continue
        dt = np.dtype([(p[0], "<" + p[1]) for p in el["props"]])
        arr = np.frombuffer(data, dtype=dt, count=el["count"], offset=pos)
        pos += arr.nbytes
        if el["name"] == "vertex":
            out["vertex"] = {p[0]: arr[p[0]] for p in el["props"]}
        elif el["name"] == "edge":
            out["edge"] = np.stack([arr["vertex1"], arr["vertex2"]], 1).astype(np.int64)
    return out


def positions(ply):
    v = ply["vertex"]
    return np.stack([v["x"], v["y"], v["z"]], 1).astype(np.float64)
