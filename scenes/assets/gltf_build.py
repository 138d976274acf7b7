"""Shared pieces of the asset scripts of this folder (make_*.py): a minimal PNG encoder, a glTF
buffer/accessor builder and the atomic write of a one-file glTF (buffers and images as data
URIs). Pure Python; each script imports it from its own folder."""
import base64
import json
import os
import struct
import zlib


def png_rgb_rows(width, height, rows):
    """Minimal PNG encoder (8-bit RGB, no filtering); `rows` holds `height` bytearrays of 3 * width bytes."""
    raw = bytearray()
    for r in rows:
        raw.append(0)
        raw.extend(r)

    def chunk(tag, data):
        c = struct.pack(">I", len(data)) + tag + data
        return c + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(bytes(raw), 9)) +
            chunk(b"IEND", b""))


def png_rgb(width, height, pixel):
    """The same from a function pixel(x, y) -> (r, g, b)."""
    rows = []
    for y in range(height):
        r = bytearray()
        for x in range(width):
            r.extend(pixel(x, y))
        rows.append(r)
    return png_rgb_rows(width, height, rows)


class Builder:
    """One binary buffer with its buffer views and accessors."""

    def __init__(self):
        self.blob = bytearray()
        self.views = []
        self.accessors = []

    def add(self, values, fmt, gltf_type, component, target, minmax=False):
        while len(self.blob) % 4:
            self.blob.append(0)
        offset = len(self.blob)
        for v in values:
            v = v if isinstance(v, tuple) else (v,)
            self.blob.extend(struct.pack("<" + fmt * len(v), *v))
        self.views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(self.blob) - offset, "target": target})
        acc = {"bufferView": len(self.views) - 1, "componentType": component, "count": len(values), "type": gltf_type}
        if minmax:
            n = len(values[0])
            acc["min"] = [min(v[i] for v in values) for i in range(n)]
            acc["max"] = [max(v[i] for v in values) for i in range(n)]
        self.accessors.append(acc)
        return len(self.accessors) - 1

    def vec3(self, v):
        return self.add(v, "f", "VEC3", 5126, 34962, minmax=True)

    def vec2(self, v):
        return self.add(v, "f", "VEC2", 5126, 34962)

    def indices(self, idx):
        return self.add(idx, "H", "SCALAR", 5123, 34963)

    def primitive(self, pos, nrm, uv, idx, material):
        return {"attributes": {"POSITION": self.vec3(pos),
                               "NORMAL": self.add(nrm, "f", "VEC3", 5126, 34962),
                               "TEXCOORD_0": self.vec2(uv)},
                "indices": self.indices(idx), "material": material}

    def buffers(self):
        return [{"byteLength": len(self.blob),
                 "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(self.blob)).decode()}]


def image_uris(pngs):
    return [{"uri": "data:image/png;base64," + base64.b64encode(im).decode()} for im in pngs]


def write_gltf(out, gltf):
    """Writes the glTF JSON to a temporary name, then renames it over `out`."""
    tmp = out + ".tmp"
    with open(tmp, "w") as f:
        json.dump(gltf, f, indent=1)
        f.write("\n")
    os.replace(tmp, out)
    print("wrote %s (%d bytes)" % (out, os.path.getsize(out)))
