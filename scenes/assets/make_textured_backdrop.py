#!/usr/bin/env python3
"""Writes textured_backdrop.gltf: a static backdrop with non-repeating texture (pure Python).

For the SfM cameras (docs/evaluation.md, "SfM cameras"): the checker and grid grounds repeat, so
SIFT matches between frames are ambiguous and many pairs see only one plane. This scene gives
COLMAP features that are unique and off the ground plane:
- a 24 m x 24 m floor (z = 0 in the project's z-up world, y = 0 in glTF) with one 1024 x 1024
  texture stretched once over it (no tiling);
- a ring wall of radius 11 m and height 5 m around the origin, facing inwards, with one
  2048 x 256 texture wrapped once around it (seam at +x).
Each texture is random shapes (discs, rectangles, triangles) of random colours over a base tone,
drawn by a seeded generator, so no two places look alike; flat-coloured shapes keep the PNGs
small. Use it with `scene: <path>/textured_backdrop.gltf` and `ground: none` in a spec.
Generated here: CC0 (no third-party content). Buffers and textures are embedded as data URIs.
Run: python3 make_textured_backdrop.py [OUT] (deterministic; seed 20).
"""
import math
import os
import random
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gltf_build import Builder, image_uris, png_rgb_rows, write_gltf  # noqa: E402


def shapes_texture(width, height, count, size_range, base, rng, wrap_x=False):
    """Rows of a texture: `count` random discs, rectangles and triangles on `base`."""
    img = [bytearray(bytes(base) * width) for _ in range(height)]

    def put(x, y, c):
        if wrap_x:
            x %= width
        elif not 0 <= x < width:
            return
        if 0 <= y < height:
            img[y][3 * x:3 * x + 3] = c

    for _ in range(count):
        c = bytes(rng.randrange(256) for _ in range(3))
        s = rng.uniform(*size_range)
        cx, cy = rng.uniform(0, width), rng.uniform(0, height)
        kind = rng.randrange(3)
        if kind == 0:  # disc
            r = s / 2
            for y in range(int(cy - r), int(cy + r) + 1):
                dy = y + 0.5 - cy
                if dy * dy > r * r:
                    continue
                half = math.sqrt(r * r - dy * dy)
                for x in range(int(cx - half), int(cx + half) + 1):
                    put(x, y, c)
        elif kind == 1:  # axis-aligned rectangle of random aspect
            w, h = s * rng.uniform(0.3, 1.5), s * rng.uniform(0.3, 1.5)
            for y in range(int(cy - h / 2), int(cy + h / 2) + 1):
                for x in range(int(cx - w / 2), int(cx + w / 2) + 1):
                    put(x, y, c)
        else:  # triangle: three random corners around the centre
            pts = [(cx + s * rng.uniform(-0.7, 0.7), cy + s * rng.uniform(-0.7, 0.7)) for _ in range(3)]
            (x0, y0), (x1, y1), (x2, y2) = pts
            area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
            if abs(area) < 1:
                continue
            for y in range(int(min(y0, y1, y2)), int(max(y0, y1, y2)) + 1):
                for x in range(int(min(x0, x1, x2)), int(max(x0, x1, x2)) + 1):
                    px, py = x + 0.5, y + 0.5
                    w0 = ((x1 - px) * (y2 - py) - (x2 - px) * (y1 - py)) / area
                    w1 = ((x2 - px) * (y0 - py) - (x0 - px) * (y2 - py)) / area
                    if w0 >= 0 and w1 >= 0 and w0 + w1 <= 1:
                        put(x, y, c)
    return img


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                              "textured_backdrop.gltf")
    rng = random.Random(20)
    floor_tex = shapes_texture(1024, 1024, 5000, (4, 40), (118, 112, 100), rng)
    wall_tex = shapes_texture(2048, 256, 3500, (3, 36), (150, 150, 156), rng, wrap_x=True)
    images = [png_rgb_rows(1024, 1024, floor_tex), png_rgb_rows(2048, 256, wall_tex)]

    b = Builder()
    # Floor: glTF y = 0, seen from above (+y), uv once over it.
    s = 12.0
    floor = b.primitive([(-s, 0.0, s), (s, 0.0, s), (s, 0.0, -s), (-s, 0.0, -s)], [(0.0, 1.0, 0.0)] * 4,
                        [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)], [0, 1, 2, 0, 2, 3], 0)
    # Ring wall: radius R, height H, n segments, normals pointing at the axis; u once around.
    R, H, n = 11.0, 5.0, 96
    pos, nrm, uv, idx = [], [], [], []
    for k in range(n + 1):
        a = 2 * math.pi * k / n
        x, z = R * math.cos(a), -R * math.sin(a)  # glTF z = -(project y)
        for y, v in ((0.0, 1.0), (H, 0.0)):
            pos.append((x, y, z))
            nrm.append((-math.cos(a), 0.0, math.sin(a)))
            uv.append((k / n, v))
    for k in range(n):
        i = 2 * k
        # Counter-clockwise seen from inside (from the axis).
        idx += [i, i + 1, i + 3, i, i + 3, i + 2]
    wall = b.primitive(pos, nrm, uv, idx, 1)

    def material(name, texture):
        return {"name": name, "doubleSided": True,
                "pbrMetallicRoughness": {"baseColorFactor": [1.0, 1.0, 1.0, 1.0], "metallicFactor": 0.0,
                                         "roughnessFactor": 0.9, "baseColorTexture": {"index": texture}}}

    gltf = {
        "asset": {"version": "2.0", "generator": "glamr-bench scenes/assets/make_textured_backdrop.py",
                  "copyright": "CC0 1.0 (generated; no third-party content)"},
        "scene": 0,
        "scenes": [{"name": "textured_backdrop", "nodes": [0, 1]}],
        "nodes": [{"name": "floor", "mesh": 0}, {"name": "ring_wall", "mesh": 1}],
        "meshes": [{"name": "floor", "primitives": [floor]}, {"name": "ring_wall", "primitives": [wall]}],
        "materials": [material("floor", 0), material("ring_wall", 1)],
        "textures": [{"source": 0, "sampler": 0}, {"source": 1, "sampler": 1}],
        "samplers": [{"magFilter": 9729, "minFilter": 9987, "wrapS": 33071, "wrapT": 33071},
                     {"magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 33071}],
        "images": image_uris(images),
        "buffers": b.buffers(),
        "bufferViews": b.views,
        "accessors": b.accessors,
    }
    write_gltf(out, gltf)

if __name__ == "__main__":
    main()
