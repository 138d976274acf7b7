// Result overlays (render/result_view.h): meshes over frames with the method's camera, the
// blending of infilled frames, the world view's framing and the camera paths.
#include "render/result_view.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "render/video.h"
#include "src/core/error.h"
#include "tests/render/render_test_util.h"
#include "tests/test_util.h"

namespace glamr::render {
namespace {

Renderer& TestRenderer() {
  static Renderer r;  // one context for this file's tests
  return r;
}

// A walking person (tests/render's clip) with a shape that changes every frame.
BodyMotion WalkMotion(int frames, const Eigen::Vector3d& offset = Eigen::Vector3d::Zero()) {
  const MotionClip c = test::TestWalkClip(frames);
  BodyMotion m;
  m.trans = c.trans;
  m.trans.rowwise() += offset.transpose();
  m.root_orient = c.root_orient;
  m.pose_body = c.pose_body;
  m.betas = Eigen::MatrixXd::Zero(frames, 10);
  for (int t = 0; t < frames; ++t) m.betas(t, 0) = 0.8 + 0.1 * t, m.betas(t, 3) = -0.5;
  return m;
}

// The same person posed directly with BodyPoser, as synth poses the people of a sequence.
RowMatX3d PoseDirectly(const BodyMotion& m, int t) {
  BodyPoser poser(DefaultBodyModel(), m.betas.row(t).transpose());
  JointMat pose;
  pose.row(0) = m.root_orient.row(t);
  for (int j = 1; j < kNumJoints; ++j) pose.row(j) = m.pose_body.block<1, 3>(t, 3 * (j - 1));
  RowMatX3d v;
  poser.Pose(pose, m.trans.row(t).transpose(), &v);
  return v;
}

struct OneView {
  ResultViewData data;
  Camera cam;
};

// One person, T frames, a fixed camera 4 m in front of the pelvis of the middle frame; the
// estimate equals the ground truth.
OneView OnePersonView(int T, int w = 160, int h = 200) {
  OneView v;
  v.data.estimate.push_back(WalkMotion(T));
  v.data.ground_truth = v.data.estimate;
  const Eigen::Vector3d target = v.data.estimate[0].trans.row(T / 2).transpose() + Eigen::Vector3d(0, 0, -0.1);
  v.cam.K = CenteredIntrinsics(220.0, w, h);
  v.cam.cam_from_world = LookAt(target + Eigen::Vector3d(0.5, -4.0, 0.3), target);
  v.cam.width = w;
  v.cam.height = h;
  v.data.est_cam_from_world.assign(T, v.cam.cam_from_world);
  v.data.gt_cam_from_world.assign(T, v.cam.cam_from_world);
  v.data.K.assign(T, v.cam.K);
  v.data.image_width = w;
  v.data.image_height = h;
  v.data.visible.assign(1, std::vector<bool>(T, true));
  v.data.infilled.assign(1, std::vector<bool>(T, false));
  return v;
}

// A benchmark-like frame: the person rendered in `color` over a plain background, and its
// instance mask (person 0).
FrameBuffers SyntheticFrame(const OneView& v, int t, const Eigen::Vector3d& color, const Eigen::Vector3d& background) {
  Scene s;
  s.ground.pattern = GroundPattern::kNone;
  s.background_rgb = background;
  Mesh m;
  m.vertices_world = PoseDirectly(v.data.ground_truth[0], t);
  m.faces = DefaultBodyModel().faces;
  m.color_rgb = color;
  m.instance_id = 0;
  s.meshes.push_back(m);
  return TestRenderer().RenderFrame(s, v.cam);
}

bool Greenish(const cv::Vec3b& p) { return p[1] > p[0] + 40 && p[1] > p[2] + 40; }

TEST(ResultView, MeshesWithTheFramesCameraCoverThePerson) {
  const int T = 6;
  OneView v = OnePersonView(T);
  ResultViewOptions o;
  o.labels = false;
  ResultViewRenderer view(&TestRenderer(), v.data, o);
  for (int t : {0, 3, 5}) {
    // The frame shows the person in green; the overlay (person colour 0, orange) must hide it.
    const FrameBuffers frame = SyntheticFrame(v, t, {0.1, 0.9, 0.1}, {1.0, 1.0, 1.0});
    const cv::Mat over = view.OverlayPanel(t, frame.bgr);
    ASSERT_EQ(over.size(), cv::Size(160, 200));
    int inside = 0, green_left = 0, outside = 0, changed = 0;
    for (int y = 0; y < over.rows; ++y)
      for (int x = 0; x < over.cols; ++x) {
        const cv::Vec3b a = frame.bgr.at<cv::Vec3b>(y, x), b = over.at<cv::Vec3b>(y, x);
        if (frame.instance.at<int>(y, x) == 0) {
          ++inside;
          green_left += Greenish(b);
        } else {
          ++outside;
          changed += cv::norm(a, b, cv::NORM_INF) > 8;
        }
      }
    EXPECT_GT(inside, 800) << "frame " << t;
    EXPECT_EQ(green_left, 0) << "frame " << t << ": the mesh leaves person pixels uncovered";
    EXPECT_LE(changed, 0.002 * outside) << "frame " << t << ": the mesh covers background pixels";
  }
}

TEST(ResultView, InfilledFramesAreBlended) {
  const int T = 3;
  OneView v = OnePersonView(T);
  const cv::Mat bg(200, 160, CV_8UC3, cv::Scalar(40, 160, 40));
  ResultViewOptions o;
  o.labels = false;
  ResultViewRenderer opaque_view(&TestRenderer(), v.data, o);
  const cv::Mat opaque = opaque_view.OverlayPanel(1, bg);
  v.data.visible[0][1] = false;
  v.data.infilled[0][1] = true;
  o.infilled_alpha = 0.45;
  ResultViewRenderer view(&TestRenderer(), v.data, o);
  const cv::Mat ghost = view.OverlayPanel(1, bg);
  const FrameBuffers mask = SyntheticFrame(v, 1, {1, 1, 1}, {0, 0, 0});
  double err = 0, from_bg = 0, from_opaque = 0;
  int n = 0;
  for (int y = 0; y < bg.rows; ++y)
    for (int x = 0; x < bg.cols; ++x) {
      if (mask.instance.at<int>(y, x) != 0) continue;
      for (int c = 0; c < 3; ++c) {
        const double b = bg.at<cv::Vec3b>(y, x)[c], m = opaque.at<cv::Vec3b>(y, x)[c], g = ghost.at<cv::Vec3b>(y, x)[c];
        err += std::abs(g - (0.45 * m + 0.55 * b));
        from_bg += std::abs(g - b);
        from_opaque += std::abs(g - m);
      }
      ++n;
    }
  ASSERT_GT(n, 1000);
  EXPECT_LT(err / (3 * n), 3.0) << "infilled pixel != 0.45 mesh + 0.55 frame";
  EXPECT_GT(from_bg / (3 * n), 20.0);
  EXPECT_GT(from_opaque / (3 * n), 20.0);
  // A person neither visible nor infilled is not drawn over the frame.
  v.data.infilled[0][1] = false;
  ResultViewRenderer none(&TestRenderer(), v.data, o);
  EXPECT_EQ(cv::norm(none.OverlayPanel(1, bg), bg, cv::NORM_INF), 0.0);
}

TEST(ResultView, FramingCameraFitsEveryPointTightly) {
  const std::vector<Eigen::Vector3d> pts = {{-3, 1, 0}, {4, -2, 0}, {0, 5, 1.8}, {1, 1, 0.5}, {-2, -6, 1.5}};
  const double margin = 0.1;
  const Camera cam = FramingCamera(pts, 320, 240, 45.0, -60.0, 35.0, margin);
  double umin = 1e9, umax = -1e9, vmin = 1e9, vmax = -1e9;
  for (const Eigen::Vector3d& p : pts) {
    const Eigen::Vector2d u = ProjectToPixel(cam, p);
    ASSERT_TRUE(u.allFinite());
    umin = std::min(umin, u.x()), umax = std::max(umax, u.x()), vmin = std::min(vmin, u.y()), vmax = std::max(vmax, u.y());
  }
  EXPECT_GE(umin, 320 * margin - 1.0);
  EXPECT_LE(umax, 320 * (1 - margin) + 1.0);
  EXPECT_GE(vmin, 240 * margin - 1.0);
  EXPECT_LE(vmax, 240 * (1 - margin) + 1.0);
  // Tight along one axis, centred along both.
  EXPECT_TRUE(umax - umin > 320 * (1 - 2 * margin) - 3 || vmax - vmin > 240 * (1 - 2 * margin) - 3);
  EXPECT_NEAR(0.5 * (umin + umax), 159.5, 3.0);
  EXPECT_NEAR(0.5 * (vmin + vmax), 119.5, 3.0);
  // Looking down at 35 degrees from azimuth -60.
  const Eigen::Vector3d fwd = cam.R().row(2).transpose();
  EXPECT_NEAR(std::asin(-fwd.z()) * 180 / M_PI, 35.0, 1e-6);
  EXPECT_NEAR(std::atan2(-fwd.y(), -fwd.x()) * 180 / M_PI, -60.0, 1e-6);
  EXPECT_THROW(FramingCamera({}, 320, 240, 45, 0, 30), Error);
}

TEST(ResultView, WorldViewFramesAllPeopleAndBothCameraPaths) {
  const int T = 8;
  ResultViewData d;
  d.estimate = {WalkMotion(T, {0, 0, 0}), WalkMotion(T, {-1, 5, 0})};
  d.ground_truth = {WalkMotion(T, {-0.8, 0.8, 0}), WalkMotion(T, {-0.2, 5.8, 0})};
  const Eigen::Matrix3d K = CenteredIntrinsics(200.0, 120, 160);
  for (int t = 0; t < T; ++t) {
    const Eigen::Vector3d target = d.estimate[0].trans.row(t).transpose();
    d.est_cam_from_world.push_back(LookAt(Eigen::Vector3d(-2 + 0.3 * t, -7, 1.5), target));
    d.gt_cam_from_world.push_back(LookAt(Eigen::Vector3d(-2.5 + 0.3 * t, -7.5, 1.7), target));
    d.K.push_back(K);
  }
  d.image_width = 120;
  d.image_height = 160;
  d.visible.assign(2, std::vector<bool>(T, true));
  ResultViewOptions o;
  o.labels = false;
  ResultViewRenderer view(&TestRenderer(), d, o);
  const Camera& wc = view.world_camera();
  EXPECT_EQ(wc.width, 640);
  EXPECT_EQ(wc.height, 480);
  auto inside = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector2d u = ProjectToPixel(wc, p);
    return u.allFinite() && u.x() >= 0 && u.x() <= wc.width - 1 && u.y() >= 0 && u.y() <= wc.height - 1;
  };
  for (int t = 0; t < T; ++t) {
    for (const auto* people : {&d.estimate, &d.ground_truth})
      for (const BodyMotion& m : *people) {
        const Eigen::Vector3d pelvis = m.trans.row(t).transpose();
        EXPECT_TRUE(inside(pelvis + Eigen::Vector3d(0, 0, 0.8))) << "head at frame " << t;
        EXPECT_TRUE(inside(pelvis - Eigen::Vector3d(0, 0, 0.9))) << "feet at frame " << t;
      }
    for (const auto* cams : {&d.est_cam_from_world, &d.gt_cam_from_world}) {
      const Mat34& c = (*cams)[t];
      EXPECT_TRUE(inside(-c.leftCols<3>().transpose() * c.col(3))) << "camera centre at frame " << t;
    }
  }
  const int t = T - 1;
  const cv::Mat world = view.WorldPanel(t);
  ASSERT_EQ(world.size(), cv::Size(640, 480));
  // Each estimated person is drawn in its colour at its pelvis (person 0 orange, 1 blue).
  for (int p = 0; p < 2; ++p) {
    const Eigen::Vector2d u = ProjectToPixel(wc, d.estimate[p].trans.row(t).transpose());
    const cv::Vec3b px = world.at<cv::Vec3b>(static_cast<int>(std::lround(u.y())), static_cast<int>(std::lround(u.x())));
    if (p == 0) EXPECT_TRUE(px[2] > px[1] && px[1] > px[0]) << px;
    else EXPECT_TRUE(px[0] > px[1] && px[1] > px[2]) << px;
  }
  // Both camera paths are drawn: magenta (result) and near-black (ground truth) pixels.
  int magenta = 0, dark = 0;
  for (int y = 0; y < world.rows; ++y)
    for (int x = 0; x < world.cols; ++x) {
      const cv::Vec3b px = world.at<cv::Vec3b>(y, x);
      magenta += px[0] > 150 && px[2] > 150 && px[1] < 90;
      dark += px[0] < 70 && px[1] < 70 && px[2] < 70;
    }
  EXPECT_GT(magenta, 50);
  EXPECT_GT(dark, 50);
  // The composed frame: overlay at the frame's size, the world view scaled to its height.
  const cv::Mat both = view.ComposeFrame(t, cv::Mat());
  EXPECT_EQ(both.rows, 160);
  EXPECT_EQ(both.cols, 120 + 213);
}

// Near-white (text) pixels of `image` in the columns [x0, x1).
int WhitePixels(const cv::Mat& image, int x0, int x1) {
  int n = 0;
  for (int y = 0; y < image.rows; ++y)
    for (int x = std::max(0, x0); x < std::min(image.cols, x1); ++x) {
      const cv::Vec3b p = image.at<cv::Vec3b>(y, x);
      n += p[0] > 250 && p[1] > 250 && p[2] > 250;  // the world background is 245 at most
    }
  return n;
}

TEST(ResultView, LabelsFitEveryCropWidth) {
  // The camera view is as wide as the benchmark's crop: its header and legend must end inside
  // it, not run on under the world view beside it.
  for (int w : {120, 200, 300, 640}) {
    OneView v = OnePersonView(300, w, 600);
    v.data.visible[0][149] = false;
    v.data.infilled[0][149] = false;  // "not estimated": the longest legend entry
    ResultViewOptions o;
    o.world_width = 320;
    o.world_height = 240;
    ResultViewRenderer view(&TestRenderer(), v.data, o);
    const cv::Mat overlay = view.OverlayPanel(149, cv::Mat());
    ASSERT_EQ(overlay.cols, w);
    EXPECT_GT(WhitePixels(overlay, 0, w), 30) << "no header at width " << w;
    EXPECT_EQ(WhitePixels(overlay, w - 2, w), 0) << "header cut at the right edge at width " << w;
    const cv::Mat world = view.WorldPanel(149);
    EXPECT_GT(WhitePixels(world, 0, world.cols), 30);
    EXPECT_EQ(WhitePixels(world, world.cols - 1, world.cols), 0) << "world legend cut at the right edge";
    EXPECT_EQ(WhitePixels(world, 0, 1), 0) << "world labels cut at the left edge";
  }
}

TEST(ResultView, SegmentsBehindTheCameraAreClipped) {
  Camera cam;
  cam.K = CenteredIntrinsics(100.0, 101, 101);
  cam.width = cam.height = 101;  // camera at the origin looking along +z (identity extrinsics)
  Eigen::Vector2d a, b;
  ASSERT_TRUE(ProjectSegment(cam, {0, 0, 2}, {1, 0, 2}, &a, &b));
  EXPECT_NEAR(a.x(), 50.0, 1e-9);
  EXPECT_NEAR(b.x(), 100.0, 1e-9);
  // From behind to in front: the behind end is moved onto the near plane (z = 0.05).
  ASSERT_TRUE(ProjectSegment(cam, {1, 0, -1}, {1, 0, 1}, &a, &b));
  EXPECT_NEAR(b.x(), 150.0, 1e-9);
  EXPECT_NEAR(a.x(), 50.0 + 100.0 * 1.0 / 0.05, 1e-6);
  EXPECT_FALSE(ProjectSegment(cam, {0, 0, -1}, {1, 0, -3}, &a, &b));
  // Drawing such segments does not crash and draws only what is in front.
  cv::Mat img(101, 101, CV_8UC3, cv::Scalar(0, 0, 0));
  DrawPolyline3d(&img, cam, {{0, 0, -1}, {0, 0, -2}}, cv::Scalar(255, 255, 255));
  EXPECT_EQ(cv::countNonZero(img.reshape(1)), 0);
  DrawPolyline3d(&img, cam, {{-0.2, 0, -1}, {-0.2, 0, 1}, {0.2, 0.2, 1}}, cv::Scalar(255, 255, 255));
  EXPECT_GT(cv::countNonZero(img.reshape(1)), 30);
  DrawCameraFrustum(&img, cam, LookAt({0, -1, 3}, {0, 0, 3}, Eigen::Vector3d::UnitZ()), cam.K, 101, 101, 0.3,
                    cv::Scalar(0, 0, 255));
}

TEST(ResultView, InconsistentInputNamesTheField) {
  OneView v = OnePersonView(4);
  v.data.K.pop_back();
  EXPECT_NE(test::ErrorOf([&] { ResultViewRenderer r(&TestRenderer(), v.data); }).find("K has 3 frames"), std::string::npos);
  v = OnePersonView(4);
  v.data.visible[0].pop_back();
  EXPECT_NE(test::ErrorOf([&] { ResultViewRenderer r(&TestRenderer(), v.data); }).find("visible of person 0"), std::string::npos);
  v = OnePersonView(4);
  v.data.estimate[0].pose_body.conservativeResize(4, 63);
  EXPECT_NE(test::ErrorOf([&] { ResultViewRenderer r(&TestRenderer(), v.data); }).find("estimate[0].pose_body"), std::string::npos);
  v = OnePersonView(4);
  v.data.ground_truth.push_back(v.data.ground_truth[0]);
  EXPECT_NE(test::ErrorOf([&] { ResultViewRenderer r(&TestRenderer(), v.data); }).find("2 ground-truth people"), std::string::npos);
}

TEST(ResultView, SequenceFramesFromImagesOrVideo) {
  const std::string dir = test::TempDir("result-view-frames");
  std::filesystem::create_directories(dir + "/a/frames");
  const cv::Scalar colors[3] = {{20, 40, 200}, {200, 60, 20}, {30, 180, 90}};
  for (int t = 0; t < 3; ++t) {
    char name[64];
    std::snprintf(name, sizeof(name), "%s/a/frames/%06d.%s", dir.c_str(), t, t == 1 ? "png" : "jpg");
    cv::imwrite(name, cv::Mat(48, 64, CV_8UC3, colors[t]));
  }
  {
    SequenceFrameReader r(dir + "/a", 64, 48);
    for (int t = 0; t < 3; ++t) EXPECT_LT(cv::norm(r.Read(t), cv::Mat(48, 64, CV_8UC3, colors[t]), cv::NORM_INF), 8) << t;
    EXPECT_NE(test::ErrorOf([&] { r.Read(3); }).find("000003.jpg"), std::string::npos);
  }
  {
    SequenceFrameReader r(dir + "/a", 80, 48);
    EXPECT_NE(test::ErrorOf([&] { r.Read(0); }).find("image_size says 80x48"), std::string::npos);
  }
  EXPECT_NE(test::ErrorOf([&] { SequenceFrameReader r(dir + "/none", 64, 48); }).find("neither frames/ nor video.mp4"),
            std::string::npos);
  if (test::RunCommand("ffmpeg -version", nullptr) != 0) GTEST_SKIP() << "ffmpeg is not installed";
  {
    Mp4Writer w(dir + "/b/video.mp4", 30.0);
    for (int t = 0; t < 3; ++t) w.Write(cv::Mat(47, 63, CV_8UC3, colors[t]));  // odd: padded by the writer
    w.Close();
  }
  SequenceFrameReader r(dir + "/b", 63, 47);
  EXPECT_EQ(r.source(), dir + "/b/video.mp4");
  for (int t = 0; t < 3; ++t) {
    const cv::Mat f = r.Read(t);
    ASSERT_EQ(f.size(), cv::Size(63, 47));
    const cv::Scalar mean = cv::mean(f);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(mean[c], colors[t][c], 20.0) << "frame " << t;
  }
  EXPECT_NE(test::ErrorOf([&] { r.Read(3); }).find("ends before frame 3"), std::string::npos);
}

}  // namespace
}  // namespace glamr::render
