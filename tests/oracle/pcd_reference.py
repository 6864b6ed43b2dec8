#!/usr/bin/env python3
"""Independent PCD decoder that derives the reference values vpod's reader is tested against.

It shares no code and no library with io/src/pcd.cpp (standard library only, its own LZF
decoder), so a value both agree on was not merely copied from our reader's output.

Usage: python3 tests/oracle/pcd_reference.py data/pcl tests/data/pcl_reference.json
"""

import fractions
import json
import math
import struct
import sys
from pathlib import Path

FNV_OFFSET_BASIS = 0xCBF29CE484222325
FNV_PRIME = 0x100000001B3
MASK64 = 0xFFFFFFFFFFFFFFFF

STRUCT_CODES = {
    ("F", 4): "f", ("F", 8): "d",
    ("I", 1): "b", ("I", 2): "h", ("I", 4): "i", ("I", 8): "q",
    ("U", 1): "B", ("U", 2): "H", ("U", 4): "I", ("U", 8): "Q",
}


class PcdError(Exception):
    pass


def fnv1a64(data):
    state = FNV_OFFSET_BASIS
    for byte in data:
        state = ((state ^ byte) * FNV_PRIME) & MASK64
    return state


def lzf_decompress(packed, expected_size):
    """LZF as liblzf defines it: control bytes below 32 start a literal run of ctrl + 1 bytes;
    otherwise the top three bits give a length (7 = add the next byte), the low five bits and the
    next byte an offset, and length + 2 bytes are copied from offset + 1 bytes back."""
    out = bytearray()
    position = 0
    while position < len(packed):
        ctrl = packed[position]
        position += 1
        if ctrl < 32:
            run = ctrl + 1
            if position + run > len(packed):
                raise PcdError("LZF literal run overruns the stream")
            out += packed[position:position + run]
            position += run
            continue
        length = ctrl >> 5
        if length == 7:
            if position >= len(packed):
                raise PcdError("LZF stream ends inside a length byte")
            length += packed[position]
            position += 1
        if position >= len(packed):
            raise PcdError("LZF stream ends inside an offset byte")
        distance = ((ctrl & 31) << 8) + packed[position] + 1
        position += 1
        length += 2
        start = len(out) - distance
        if start < 0:
            raise PcdError("LZF back-reference points before the start of the output")
        if distance >= length:
            out += out[start:start + length]
        else:
            # An overlapping reference repeats bytes it is itself producing.
            for i in range(length):
                out.append(out[start + i])
    if len(out) != expected_size:
        raise PcdError(f"LZF stream inflates to {len(out)} bytes, the header says {expected_size}")
    return bytes(out)


def nearest_float32(token):
    """Packs a decimal number as the float32 nearest to its exact value (ties to even), as a correctly
    rounding strtof does. Rounding first to double and then to float32 is wrong for a few inputs."""
    lowered = token.lower().lstrip("+-")
    if lowered in ("nan", "inf", "infinity"):
        return struct.pack("<f", float(token))
    exact = fractions.Fraction(token)
    candidate = struct.unpack("<f", struct.pack("<f", float(token)))[0]
    bits = struct.unpack("<I", struct.pack("<f", candidate))[0]
    best = None
    for neighbour_bits in (bits - 1, bits, bits + 1):
        if not 0 <= neighbour_bits <= 0xFFFFFFFF:
            continue
        value = struct.unpack("<f", struct.pack("<I", neighbour_bits))[0]
        if not math.isfinite(value):
            continue
        error = abs(fractions.Fraction(value) - exact)
        key = (error, neighbour_bits & 1)
        if best is None or key < best[0]:
            best = (key, neighbour_bits)
    return struct.pack("<I", best[1])


def encode_text_value(token, type_letter, size):
    if type_letter == "F" and size == 4:
        return nearest_float32(token)
    if type_letter == "F":
        return struct.pack("<d", float(token))
    return struct.pack("<" + STRUCT_CODES[(type_letter, size)], int(token))


def parse_header(data):
    header = {"viewpoint": [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0], "height": 1}
    position = 0
    while True:
        end = data.find(b"\n", position)
        if end < 0:
            raise PcdError("no DATA line")
        line = data[position:end].decode("ascii").strip()
        position = end + 1
        if not line or line.startswith("#"):
            continue
        keyword, *values = line.split()
        if keyword == "VERSION":
            continue
        if keyword == "FIELDS":
            header["names"] = values
        elif keyword == "SIZE":
            header["sizes"] = [int(v) for v in values]
        elif keyword == "TYPE":
            header["types"] = values
        elif keyword == "COUNT":
            header["counts"] = [int(v) for v in values]
        elif keyword in ("WIDTH", "HEIGHT", "POINTS"):
            header[keyword.lower()] = int(values[0])
        elif keyword == "VIEWPOINT":
            header["viewpoint"] = [float(v) for v in values]
        elif keyword == "DATA":
            header["encoding"] = values[0]
            header["data_offset"] = position
            break
        else:
            raise PcdError(f"unknown header line {line!r}")
    names = header["names"]
    counts = header.get("counts", [1] * len(names))
    if not len(names) == len(header["sizes"]) == len(header["types"]) == len(counts):
        raise PcdError("FIELDS, SIZE, TYPE and COUNT disagree in length")
    header["fields"] = [
        {"name": n, "type": t, "size": s, "count": c}
        for n, t, s, c in zip(names, header["types"], header["sizes"], counts)
    ]
    header.setdefault("points", header["width"] * header["height"])
    if header["width"] * header["height"] != header["points"]:
        raise PcdError("WIDTH x HEIGHT disagrees with POINTS")
    return header


def field_bytes_ascii(body, fields, points):
    """Per field, the values of every point encoded into the declared type, point after point."""
    columns = [bytearray() for _ in fields]
    rows = [line.split() for line in body.decode("ascii").splitlines() if line.strip()]
    if len(rows) != points:
        raise PcdError(f"{len(rows)} data lines for {points} points")
    for row in rows:
        if len(row) != sum(f["count"] for f in fields):
            raise PcdError(f"data line with {len(row)} values")
        tokens = iter(row)
        for column, field in zip(columns, fields):
            for _ in range(field["count"]):
                column += encode_text_value(next(tokens), field["type"], field["size"])
    return [bytes(c) for c in columns]


def check_ascii_decoding(body, fields, columns):
    """The decoder checks itself against the text: each float32 it produced, printed with as many
    significant digits as its token has, must be exactly the token's number."""
    rows = [line.split() for line in body.decode("ascii").splitlines() if line.strip()]
    element = 0
    for field, column in zip(fields, columns):
        if (field["type"], field["size"]) != ("F", 4):
            element += field["count"]
            continue
        values = float32_values(column)
        for point, row in enumerate(rows):
            for e in range(field["count"]):
                token = row[element + e]
                value = values[point * field["count"] + e]
                if token.lower().lstrip("+-") in ("nan", "inf", "infinity"):
                    if str(value) != str(float(token)):
                        raise PcdError(f"{token!r} decoded as {value!r}")
                    continue
                digits = len(token.lower().split("e")[0].replace("-", "").replace("+", "").replace(".", "")
                             .lstrip("0")) or 1
                if fractions.Fraction(f"{value:.{digits}g}") != fractions.Fraction(token):
                    raise PcdError(f"point {point} field {field['name']}: {token!r} decoded as {value!r}")
        element += field["count"]


def field_bytes_binary(body, fields, points):
    step = sum(f["size"] * f["count"] for f in fields)
    if len(body) < points * step:
        raise PcdError("binary data is truncated")
    columns = []
    offset = 0
    for field in fields:
        width = field["size"] * field["count"]
        columns.append(b"".join(body[p * step + offset:p * step + offset + width] for p in range(points)))
        offset += width
    return columns


def field_bytes_compressed(body, fields, points):
    compressed_size, raw_size = struct.unpack("<II", body[:8])
    raw = lzf_decompress(body[8:8 + compressed_size], raw_size)
    step = sum(f["size"] * f["count"] for f in fields)
    if raw_size != points * step:
        raise PcdError("uncompressed size disagrees with POINTS")
    columns = []
    offset = 0
    for field in fields:
        width = field["size"] * field["count"]
        # Field-major: each field's block already lists point after point.
        columns.append(raw[points * offset:points * (offset + width)])
        offset += width
    return columns


def decode(path):
    data = path.read_bytes()
    header = parse_header(data)
    body = data[header["data_offset"]:]
    fields, points = header["fields"], header["points"]
    decoders = {"ascii": field_bytes_ascii, "binary": field_bytes_binary,
                "binary_compressed": field_bytes_compressed}
    if header["encoding"] not in decoders:
        raise PcdError(f"unknown DATA {header['encoding']}")
    columns = decoders[header["encoding"]](body, fields, points)
    if header["encoding"] == "ascii":
        check_ascii_decoding(body, fields, columns)
    return header, columns


def float32_values(column):
    return [v[0] for v in struct.iter_unpack("<f", column)]


def reference(path):
    header, columns = decode(path)
    by_name = {f["name"]: c for f, c in zip(header["fields"], columns)}
    for axis in "xyz":
        field = next(f for f in header["fields"] if f["name"] == axis)
        if (field["type"], field["size"], field["count"]) != ("F", 4, 1):
            raise PcdError(f"field {axis} is not a single float32")
    xs, ys, zs = (float32_values(by_name[a]) for a in "xyz")
    valid = [point for point in zip(xs, ys, zs) if not any(map(math.isnan, point))]
    entry = {
        "encoding": header["encoding"],
        "fields": header["fields"],
        "width": header["width"],
        "height": header["height"],
        "points": header["points"],
        "viewpoint": header["viewpoint"],
        "invalid_points": header["points"] - len(valid),
        "field_fnv1a64": {f["name"]: f"{fnv1a64(c):016x}" for f, c in zip(header["fields"], columns)},
    }
    if valid:
        entry["bbox_min"] = [min(p[a] for p in valid) for a in range(3)]
        entry["bbox_max"] = [max(p[a] for p in valid) for a in range(3)]
        entry["first_valid"] = list(valid[0])
        entry["last_valid"] = list(valid[-1])
    return entry


def main(argv):
    if len(argv) != 3:
        sys.exit(__doc__)
    source, target = Path(argv[1]), Path(argv[2])
    result = {path.name: reference(path) for path in sorted(source.glob("*.pcd"))}
    target.write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main(sys.argv)
