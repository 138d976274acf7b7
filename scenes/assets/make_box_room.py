#!/usr/bin/env python3
"""Writes box_room.gltf: a small static glTF 2.0 test scene for the renderer (pure Python).

A 6 m x 6 m room (glTF y-up, metres): a textured tiled floor (no normals stored, so loaders
must compute them), a back and a left wall, a rotated crate and a pillar nested under a group
node (node hierarchy with translation/rotation/scale). Buffers and the texture are embedded
as data URIs so the scene is one file. Run from anywhere: python3 make_box_room.py [OUT].
"""
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gltf_build import Builder, image_uris, png_rgb, write_gltf  # noqa: E402


def tile(x, y):
    """A 32x32 floor tile: warm tile with dark grout and a diagonal shade."""
    if x < 2 or y < 2:
        return (70, 60, 50)
    v = 165 + (x + y) // 2
    return (v, int(v * 0.82), int(v * 0.62))


def cube():
    """Unit cube centred at the origin, 24 vertices (flat normals), outward CCW winding."""
    pos, nrm, idx = [], [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            u, w = (axis + 1) % 3, (axis + 2) % 3
            base = len(pos)
            for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                p = [0.0, 0.0, 0.0]
                p[axis], p[u], p[w] = 0.5 * sign, 0.5 * a, 0.5 * b
                n = [0.0, 0.0, 0.0]
                n[axis] = sign
                pos.append(tuple(p))
                nrm.append(tuple(n))
            if sign > 0:
                idx += [base, base + 1, base + 2, base, base + 2, base + 3]
            else:
                idx += [base, base + 2, base + 1, base, base + 3, base + 2]
    return pos, nrm, idx


def quad(corners, uv=None):
    """Two triangles of a planar quad given counter-clockwise as seen from its front."""
    return corners, [0, 1, 2, 0, 2, 3], uv


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(os.path.abspath(__file__)), "box_room.gltf")
    b = Builder()
    meshes, materials = [], []

    def material(name, color, texture=None, double_sided=False):
        m = {"name": name, "pbrMetallicRoughness": {"baseColorFactor": list(color) + [1.0], "metallicFactor": 0.0,
                                                     "roughnessFactor": 0.9}, "doubleSided": double_sided}
        if texture is not None:
            m["pbrMetallicRoughness"]["baseColorTexture"] = {"index": texture}
        materials.append(m)
        return len(materials) - 1

    floor_mat = material("floor", (1.0, 1.0, 1.0), texture=0)
    wall_mat = material("wall", (0.86, 0.83, 0.76))
    crate_mat = material("crate", (0.72, 0.25, 0.20))
    pillar_mat = material("pillar", (0.35, 0.45, 0.70))

    # Floor: y = 0, seen from above (+y); no NORMAL attribute on purpose.
    s = 3.0
    fc, fi, _ = quad([(-s, 0.0, s), (s, 0.0, s), (s, 0.0, -s), (-s, 0.0, -s)])
    fuv = [(0.0, 0.0), (6.0, 0.0), (6.0, 6.0), (0.0, 6.0)]
    meshes.append({"name": "floor", "primitives": [{"attributes": {"POSITION": b.vec3(fc), "TEXCOORD_0": b.vec2(fuv)},
                                                    "indices": b.indices(fi), "material": floor_mat}]})
    # Walls facing into the room.
    h = 2.5
    walls = [
        [(-s, 0.0, -s), (s, 0.0, -s), (s, h, -s), (-s, h, -s)],  # back wall, faces +z
        [(-s, 0.0, s), (-s, 0.0, -s), (-s, h, -s), (-s, h, s)],  # left wall, faces +x
    ]
    prims = []
    for wc in walls:
        n = (0.0, 0.0, 1.0) if wc[0][2] == wc[1][2] else (1.0, 0.0, 0.0)
        prims.append({"attributes": {"POSITION": b.vec3(wc), "NORMAL": b.vec3([n] * 4)},
                      "indices": b.indices([0, 1, 2, 0, 2, 3]), "material": wall_mat})
    meshes.append({"name": "walls", "primitives": prims})
    cp, cn, ci = cube()
    cube_pos, cube_nrm, cube_idx = b.vec3(cp), b.vec3(cn), b.indices(ci)
    meshes.append({"name": "crate", "primitives": [{"attributes": {"POSITION": cube_pos, "NORMAL": cube_nrm},
                                                    "indices": cube_idx, "material": crate_mat}]})
    meshes.append({"name": "pillar", "primitives": [{"attributes": {"POSITION": cube_pos, "NORMAL": cube_nrm},
                                                     "indices": cube_idx, "material": pillar_mat}]})

    a = math.radians(30.0)
    nodes = [
        {"name": "floor", "mesh": 0},
        {"name": "walls", "mesh": 1},
        {"name": "crate", "mesh": 2, "translation": [1.6, 0.35, -1.4],
         "rotation": [0.0, math.sin(a / 2), 0.0, math.cos(a / 2)], "scale": [0.7, 0.7, 0.7]},
        {"name": "group", "translation": [-1.8, 0.0, -1.8], "children": [4]},
        {"name": "pillar", "mesh": 3, "translation": [0.0, 1.0, 0.0], "scale": [0.4, 2.0, 0.4]},
    ]
    texture = png_rgb(32, 32, tile)
    gltf = {
        "asset": {"version": "2.0", "generator": "glamr-bench scenes/assets/make_box_room.py"},
        "scene": 0,
        "scenes": [{"name": "box_room", "nodes": [0, 1, 2, 3]}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": materials,
        "textures": [{"source": 0, "sampler": 0}],
        "samplers": [{"magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 10497}],
        "images": image_uris([texture]),
        "buffers": b.buffers(),
        "bufferViews": b.views,
        "accessors": b.accessors,
    }
    write_gltf(out, gltf)

if __name__ == "__main__":
    main()
