// `glamr export coco`: a small two-person benchmark with an occluder exported as COCO keypoint
// JSON, read back with Python's json (and numpy for the benchmark's own arrays): counts, one
// projected joint per annotation, visibility flags against obs.npz's joint_visible, boxes
// against obs.npz's bbox, and clear errors for a folder that is not a benchmark.
#include <gtest/gtest.h>

#include <filesystem>

#include "src/core/fs.h"
#include "tests/test_util.h"

namespace glamr {
namespace {
namespace fs = std::filesystem;

constexpr const char* kSpec = R"YAML(
frames: 12
fps: 30
seed: 11
sequences: 2
people:
  - motion: procedural
    start: [0, 0]
    heading_deg: 90
  - motion: procedural
    start: [1.0, 1.2]
    heading_deg: -90
camera:
  type: static
  width: 240
  height: 200
  focal_px: 230
  position: [6.0, 0, 1.6]
  look_at: [0, 0, 0.9]
crop:
  width: 160
  height: 160
  magnitude_px: 10
  period_frames: 10
occluders:
  - type: box
    position: [2.5, 0.3]
    size: [0.4, 0.6, 1.0]
ground: checker
)YAML";

// Reads the JSON with json only and the arrays with numpy; prints one line of counts and fails
// (non-zero exit) on any mismatch.
constexpr const char* kCheck = R"PY(
import json, sys, numpy as np
bench, path = sys.argv[1], sys.argv[2]
d = json.load(open(path))
cat = d["categories"][0]
assert cat["name"] == "person" and len(cat["keypoints"]) == 17 and len(cat["skeleton"]) == 19, cat
images = {im["id"]: im for im in d["images"]}
assert len(images) == len(d["images"])
seqs = sorted({im["sequence"] for im in d["images"]})
n_ann = n_checked = n_vis = n_occ = n_box = 0
per_seq = {}
for s in seqs:
    gt = np.load(f"{bench}/{s}/gt.npz"); obs = np.load(f"{bench}/{s}/obs.npz")
    per_seq[s] = (gt, obs)
    P, T = gt["trans"].shape[:2]
    assert sum(im["sequence"] == s for im in d["images"]) == T
for a in d["annotations"]:
    im = images[a["image_id"]]
    gt, obs = per_seq[im["sequence"]]
    p, t = a["track_id"], im["frame_index"]
    assert im["file_name"] == f"{im['sequence']}/frames/{t:06d}.jpg", im
    import os; assert os.path.exists(f"{bench}/{im['file_name']}"), im["file_name"]
    kp = np.array(a["keypoints"], dtype=float).reshape(17, 3)
    assert a["num_keypoints"] == int((kp[:, 2] > 0).sum()) > 0
    # left_knee (COCO 13) is SMPL joint 4: project joints_world with K and cam_from_world.
    X = np.append(gt["joints_world"][p, t, 4], 1.0)
    c = (gt["cam_from_world"][t] @ X)[:3]
    u = (gt["K"][t] @ c)[:2] / (gt["K"][t] @ c)[2]
    W, H = gt["image_size"]
    inside = c[2] > 0 and -0.5 <= u[0] < W - 0.5 and -0.5 <= u[1] < H - 0.5
    if inside:
        assert np.abs(kp[13, :2] - u).max() < 1e-6, (kp[13], u)
        assert kp[13, 2] == (2 if obs["joint_visible"][p, t, 4] else 1), (kp[13], obs["joint_visible"][p, t, 4])
        n_checked += 1
    else:
        assert kp[13, 2] == 0 and kp[13, 0] == 0 and kp[13, 1] == 0, kp[13]
    # Every keypoint's flag agrees with joint_visible where it is labelled.
    src = [15, 15, 15, 15, 15, 16, 17, 18, 19, 20, 21, 1, 2, 4, 5, 7, 8]
    for k in range(17):
        if kp[k, 2] > 0:
            assert (kp[k, 2] == 2) == bool(obs["joint_visible"][p, t, src[k]]), (k, kp[k])
    n_vis += int((kp[:, 2] == 2).sum()); n_occ += int((kp[:, 2] == 1).sum())
    assert a["detected"] == bool(obs["visible"][p, t])
    if obs["visible"][p, t]:
        x0, y0, x1, y1 = obs["bbox"][p, t]
        assert np.abs(np.array(a["bbox"]) - [x0, y0, x1 - x0, y1 - y0]).max() < 1e-6, (a["bbox"], obs["bbox"][p, t])
        n_box += 1
    n_ann += 1
print(f"images {len(images)} annotations {n_ann} left_knee_checked {n_checked} boxes_checked {n_box} visible {n_vis} occluded {n_occ}")
)PY";

std::string Glamr(const std::string& args, int* rc) {
  std::string out;
  *rc = test::RunCommand(test::GlamrBinary() + " " + args + " 2>&1", &out);
  return out;
}

TEST(CliExportCoco, RoundTripsThroughPythonJson) {
  const std::string python = test::PythonWithNumpy();
  GLAMR_REQUIRE_TOOL(python, "python3-numpy");
  const std::string dir = test::TempDir("cli-export-coco");
  AtomicWriteFile(dir + "/spec.yaml", std::string(kSpec));
  int rc = 0;
  std::string out = Glamr("synth " + dir + "/spec.yaml --out " + dir + "/bench --quiet", &rc);
  ASSERT_EQ(rc, 0) << out;
  out = Glamr("export coco " + dir + "/bench --out " + dir + "/coco.json", &rc);
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("2 sequences, 24 images"), std::string::npos) << out;
  AtomicWriteFile(dir + "/check.py", std::string(kCheck));
  std::string py;
  ASSERT_EQ(test::RunCommand(python + " " + dir + "/check.py " + dir + "/bench " + dir + "/coco.json 2>&1", &py), 0) << py;
  int images = 0, anns = 0, knees = 0, boxes = 0, vis = 0, occ = 0;
  ASSERT_EQ(std::sscanf(py.c_str(), "images %d annotations %d left_knee_checked %d boxes_checked %d visible %d occluded %d",
                        &images, &anns, &knees, &boxes, &vis, &occ), 6) << py;
  EXPECT_EQ(images, 24);
  EXPECT_GE(anns, 30) << py;   // two people in most of 24 frames
  EXPECT_GE(knees, 20) << py;
  EXPECT_GE(boxes, 20) << py;
  EXPECT_GT(vis, 0) << py;
  EXPECT_GT(occ, 0) << py;     // the box and the other person occlude some joints
}

TEST(CliExportCoco, NotABenchmarkIsAClearError) {
  const std::string dir = test::TempDir("cli-export-coco-bad");
  int rc = 0;
  std::string out = Glamr("export coco " + dir + " --out " + dir + "/coco.json", &rc);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_NE(out.find("no complete seq_* folders"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir + "/coco.json"));
  fs::create_directories(dir + "/seq_0000");
  AtomicWriteFile(dir + "/seq_0000/gt.npz", std::string("not a zip"));
  out = Glamr("export coco " + dir + "/seq_0000 --out " + dir + "/coco.json", &rc);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_NE(out.find("obs.npz: file not found"), std::string::npos) << out;
}

}  // namespace
}  // namespace glamr
