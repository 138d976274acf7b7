#!/usr/bin/env python3
"""Writes the small seed corpora of fuzz/corpus/ that are generated (npy/npz, AMASS, obs, glb,
BVH, ASF/AMC); the specs and the glTF text scene are copies of scenes/. Run from anywhere:
    /usr/bin/python3 fuzz/make_corpus.py
Deterministic: the same files every time."""
import base64
import io
import json
import os
import struct
import zipfile

import numpy as np

here = os.path.dirname(os.path.abspath(__file__))
corpus = os.path.join(here, "corpus")


def put(target, name, data):
    os.makedirs(os.path.join(corpus, target), exist_ok=True)
    with open(os.path.join(corpus, target, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def npy(a):
    b = io.BytesIO()
    np.save(b, a, allow_pickle=False)
    return b.getvalue()


def npz(arrays, compress):
    # Fixed timestamps so that the bytes do not change between runs.
    b = io.BytesIO()
    with zipfile.ZipFile(b, "w", zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED) as z:
        for k, v in arrays.items():
            info = zipfile.ZipInfo(k + ".npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED
            z.writestr(info, npy(v))
    return b.getvalue()


rng = np.random.default_rng(19)

# npy / npz: every dtype the reader knows, a scalar, an empty array, a string.
put("npy", "f8.npy", npy(np.arange(6, dtype="<f8").reshape(2, 3)))
put("npy", "f4.npy", npy(np.array([1.5, -2, np.inf], dtype="<f4")))
put("npy", "i8.npy", npy(np.array([[1, -2], [3, 4]], dtype="<i8")))
put("npy", "u1.npy", npy(np.array([0, 255], dtype="u1")))
put("npy", "b1.npy", npy(np.array([True, False])))
put("npy", "str.npy", npy(np.array("CMU")))
put("npy", "scalar.npy", npy(np.array(3.0)))
put("npy", "empty.npy", npy(np.zeros((0, 3))))
mixed = {"a": np.arange(4.0), "b": np.array([[1, 2]], dtype="<i4"), "s": np.array("x"), "e": np.zeros((0,))}
put("npy", "stored.npz", npz(mixed, False))
put("npy", "deflated.npz", npz(mixed, True))

# AMASS: SMPL-H (156) and SMPL-X (165) widths, 4 frames; and a motion-library clip (72).
for width in (156, 165):
    poses = rng.normal(0, 0.2, (4, width))
    a = {"poses": poses, "trans": rng.normal(0, 0.1, (4, 3)) + [0, 0, 0.9], "mocap_framerate": np.array(60.0),
         "betas": np.zeros(16), "gender": np.array("neutral")}
    put("amass", f"smpl{'h' if width == 156 else 'x'}.npz", npz(a, width == 165))
clip = {"poses": rng.normal(0, 0.2, (3, 72)), "trans": np.zeros((3, 3)), "betas": np.zeros(10),
        "mocap_framerate": np.array(30.0), "name": np.array("c"), "source": np.array("s"), "licence": np.array("CC0"),
        "skeleton": np.array("smpl")}
put("amass", "clip.npz", npz(clip, True))

# obs.npz: 1 person, 3 frames (docs/estimates-format.md), one hidden frame.
T = 3
obs = {"visible": np.array([[1, 0, 1]], dtype="u1"), "fps": np.array(30.0),
       "K": np.array([[1000.0, 0, 500], [0, 1000, 500], [0, 0, 1]]),
       "keypoints_2d": rng.uniform(0, 1000, (1, T, 24, 3)),
       "est_root_cam": np.tile([0.1, 0.2, 4.0], (1, T, 1)),
       "est_root_orient_cam": rng.normal(0, 0.3, (1, T, 3)),
       "est_pose_body": rng.normal(0, 0.2, (1, T, 69)),
       "est_betas": np.zeros((1, T, 10))}
put("obs", "obs.npz", npz(obs, False))
obs["K"] = np.tile(obs["K"], (T, 1, 1))
put("obs", "obs_perframe_k.npz", npz(obs, True))

# glTF: one triangle, as .gltf with an embedded buffer and as .glb.
pos = np.array([0, 0, 0, 1, 0, 0, 0, 1, 0], dtype="<f4").tobytes()
idx = np.array([0, 1, 2, 0], dtype="<u2").tobytes()
buf = pos + idx
doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
       "nodes": [{"mesh": 0, "name": "tri", "translation": [0, 0, 1]}],
       "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}],
       "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [1, 0, 0, 1]}, "doubleSided": True}],
       "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
                     {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}],
       "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
       "buffers": [{"byteLength": len(buf), "uri": "data:application/octet-stream;base64," + base64.b64encode(buf).decode()}]}
put("gltf", "triangle.gltf", json.dumps(doc, indent=1))
glb_doc = dict(doc)
glb_doc["buffers"] = [{"byteLength": len(buf)}]
j = json.dumps(glb_doc).encode()
j += b" " * ((4 - len(j) % 4) % 4)
binc = buf + b"\0" * ((4 - len(buf) % 4) % 4)
glb = struct.pack("<4sII", b"glTF", 2, 12 + 8 + len(j) + 8 + len(binc)) + struct.pack("<I4s", len(j), b"JSON") + j
glb += struct.pack("<I4s", len(binc), b"BIN\0") + binc
put("gltf", "triangle.glb", glb)

# BVH: a three-joint rig (positions and rotations), two frames; and a rig in CMU's names.
put("bvh", "tiny.bvh", """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT Leg
  {
    OFFSET 0 -10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 -5 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.0083333
1 2 3 0 0 0 0 0 0
0 90 0 90 0 0 90 0 0
""")
joints = ["LHipJoint", "LeftUpLeg", "LeftLeg", "LeftFoot"]
text = "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"
for k, j_ in enumerate(joints):
    text += "  " * (k + 1) + f"JOINT {j_}\n" + "  " * (k + 1) + "{\n" + "  " * (k + 2) + "OFFSET 0 -1 0\n"
    text += "  " * (k + 2) + "CHANNELS 3 Zrotation Yrotation Xrotation\n"
text += "  " * 6 + "End Site\n" + "  " * 6 + "{\n" + "  " * 7 + "OFFSET 0 -1 0\n" + "  " * 6 + "}\n"
for k in range(len(joints), 0, -1):
    text += "  " * k + "}\n"
text += "}\nMOTION\nFrames: 3\nFrame Time: 0.033333\n"
for t in range(3):
    text += " ".join(f"{v:.3f}" for v in rng.normal(0, 10, 6 + 3 * len(joints))) + "\n"
put("bvh", "chain.bvh", text)

# ASF/AMC: a root and two bones, and two frames ("#AMC" line between them; fuzz_asf_amc.cc).
asf = """:version 1.10
:name tiny
:units
  mass 1.0
  length 0.45
  angle deg
:documentation
  a three-bone test skeleton
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name lfemur
     direction 0 -1 0
     length 7.5
     axis 0 0 20 XYZ
    dof rx ry rz
    limits (-160.0 20.0)
           (-70.0 70.0)
           (-60.0 70.0)
  end
  begin
     id 2
     name ltibia
     direction 0 -1 0
     length 7.6
     axis 0 0 20 XYZ
    dof rx
    limits (-10.0 170.0)
  end
:hierarchy
  begin
    root lfemur
    lfemur ltibia
  end
"""
amc = """#!OML:ASF tiny.asf
:FULLY-SPECIFIED
:DEGREES
1
root 1.0 17.0 -3.0 -2.0 5.0 -1.0
lfemur -20 3 10
ltibia 40
2
root 1.1 17.0 -3.0 -2.0 5.5 -1.0
lfemur -22 3 10
ltibia 42
"""
put("asf_amc", "tiny.asf_amc", asf + "\n#AMC\n" + amc)
