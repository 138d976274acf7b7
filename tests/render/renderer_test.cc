#include "render/renderer.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "render/video.h"
#include "src/core/error.h"
#include "tests/render/render_test_util.h"
#include "tests/test_util.h"

namespace glamr::render {
namespace {

Renderer& SharedRenderer() {
  static Renderer r;  // one context per test process (creating one costs ~50 ms)
  return r;
}

Camera TestCamera(int w, int h) {
  Camera c;
  c.width = w;
  c.height = h;
  c.K << 300.0, 0.0, 157.3, 0.0, 310.0, 121.8, 0.0, 0.0, 1.0;
  c.K(0, 0) *= w / 320.0;
  c.K(0, 2) *= w / 320.0;
  c.K(1, 1) *= h / 240.0;
  c.K(1, 2) *= h / 240.0;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1.0, -0.4).normalized()).toRotationMatrix();
  c.cam_from_world.leftCols<3>() = R;
  c.cam_from_world.col(3) = Eigen::Vector3d(0.3, -0.2, 1.5);
  return c;
}

// World point seen at OpenCV pixel (u, v) at camera depth z.
Eigen::Vector3d BackProject(const Camera& c, double u, double v, double z) {
  const Eigen::Vector3d x_cam = z * (c.K.inverse() * Eigen::Vector3d(u, v, 1.0));
  return c.R().transpose() * (x_cam - c.t());
}

// A disc of `radius` around `center`, facing the camera centre (a fan of triangles).
Mesh Disc(const Camera& c, const Eigen::Vector3d& center, double radius, int id) {
  const Eigen::Vector3d axis = (center - c.center_world()).normalized();
  const Eigen::Vector3d a = axis.unitOrthogonal(), b = axis.cross(a);
  const int n = 48;
  Mesh m;
  m.vertices_world.resize(n + 1, 3);
  m.faces.resize(n, 3);
  m.vertices_world.row(0) = center.transpose();
  for (int i = 0; i < n; ++i) {
    const double t = 2 * M_PI * i / n;
    m.vertices_world.row(i + 1) = (center + radius * (std::cos(t) * a + std::sin(t) * b)).transpose();
    m.faces.row(i) << 0, 1 + i, 1 + (i + 1) % n;
  }
  m.two_sided = true;
  m.instance_id = id;
  return m;
}

// GLAMR_RENDER_TEST_DUMP=DIR writes a test's buffers as PNGs for a person to look at.
void DumpForViewing(const FrameBuffers& fb, const std::string& name) {
  const char* dir = std::getenv("GLAMR_RENDER_TEST_DUMP");
  if (!dir || !*dir) return;
  WritePng(std::string(dir) + "/" + name + "_bgr.png", fb.bgr);
  cv::Mat ids;
  fb.instance.convertTo(ids, CV_8U, 30, 30);
  WritePng(std::string(dir) + "/" + name + "_instance.png", ids);
  cv::Mat d;
  fb.depth_m.convertTo(d, CV_8U, 255.0 / 8.0);
  WritePng(std::string(dir) + "/" + name + "_depth.png", d);
}

Scene EmptyScene() {
  Scene s;
  s.ground.pattern = GroundPattern::kNone;
  return s;
}

TEST(Renderer, ContextAndRendererString) {
  Renderer& r = SharedRenderer();
  EXPECT_NE(r.backend(), Backend::kAuto);
  EXPECT_FALSE(r.gl_renderer().empty());
  EXPECT_FALSE(r.gl_version().empty());
}

TEST(Renderer, ParseBackend) {
  EXPECT_EQ(ParseBackend("osmesa"), Backend::kOsmesa);
  EXPECT_EQ(ParseBackend("egl"), Backend::kEgl);
  EXPECT_EQ(ParseBackend("auto"), Backend::kAuto);
  EXPECT_THROW(ParseBackend("vulkan", "--backend"), Error);
}

// Vertices land at K [R|t] X: the centroid of the pixels covered by a small polygon equals
// the area centroid of its vertices projected with OpenCV's formula (to digitisation noise);
// a half-pixel convention error would shift it by 0.5.
TEST(Renderer, VerticesLandAtOpenCvProjection) {
  const Camera cam = TestCamera(320, 240);
  Scene s = EmptyScene();
  const double pix[][2] = {{160.0, 120.0}, {20.3, 17.7}, {298.6, 30.2}, {40.1, 218.9}, {290.5, 210.5}, {101.25, 77.75}};
  const double depth[] = {1.0, 2.5, 4.0, 1.7, 3.3, 6.0};
  for (int i = 0; i < 6; ++i)
    s.meshes.push_back(Disc(cam, BackProject(cam, pix[i][0], pix[i][1], depth[i]), 14.0 * depth[i] / cam.K(0, 0), i + 1));
  const FrameBuffers fb = SharedRenderer().RenderFrame(s, cam);
  double worst = 0;
  for (int i = 0; i < 6; ++i) {
    double su = 0, sv = 0, n = 0;
    for (int v = 0; v < fb.instance.rows; ++v)
      for (int u = 0; u < fb.instance.cols; ++u)
        if (fb.instance.at<int>(v, u) == i + 1) {
          su += u;
          sv += v;
          ++n;
        }
    ASSERT_GT(n, 50) << "disc " << i;
    // Area centroid of the projected polygon (the fan's rim).
    const Mesh& m = s.meshes[static_cast<size_t>(i)];
    double area = 0;
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    const int rim = static_cast<int>(m.vertices_world.rows()) - 1;
    for (int k = 0; k < rim; ++k) {
      const Eigen::Vector2d p = ProjectToPixel(cam, m.vertices_world.row(1 + k).transpose());
      const Eigen::Vector2d q = ProjectToPixel(cam, m.vertices_world.row(1 + (k + 1) % rim).transpose());
      const double cross = p.x() * q.y() - q.x() * p.y();
      area += cross;
      c += cross * (p + q);
    }
    c /= 3 * area;
    EXPECT_NEAR(su / n, c.x(), 0.12) << "disc " << i;
    EXPECT_NEAR(sv / n, c.y(), 0.12) << "disc " << i;
    worst = std::max({worst, std::abs(su / n - c.x()), std::abs(sv / n - c.y())});
  }
  std::printf("worst centroid error %.3f px\n", worst);
}

// A quad whose corners project to (9.75, 5.75) and (20.25, 15.25) covers exactly the pixels
// whose OpenCV centres lie inside: columns 10..20, rows 6..15 (a half-pixel error would not).
TEST(Renderer, PixelCentreCoverageIsExact) {
  const Camera cam = TestCamera(64, 48);
  Scene s = EmptyScene();
  Mesh q;
  q.vertices_world.resize(4, 3);
  const double z = 2.0;
  q.vertices_world.row(0) = BackProject(cam, 9.75, 5.75, z).transpose();
  q.vertices_world.row(1) = BackProject(cam, 20.25, 5.75, z).transpose();
  q.vertices_world.row(2) = BackProject(cam, 20.25, 15.25, z).transpose();
  q.vertices_world.row(3) = BackProject(cam, 9.75, 15.25, z).transpose();
  q.faces.resize(2, 3);
  q.faces << 0, 1, 2, 0, 2, 3;
  q.two_sided = true;
  q.instance_id = 3;
  s.meshes.push_back(q);
  const FrameBuffers fb = SharedRenderer().RenderFrame(s, cam);
  for (int v = 0; v < 48; ++v)
    for (int u = 0; u < 64; ++u) {
      const bool inside = u >= 10 && u <= 20 && v >= 6 && v <= 15;
      EXPECT_EQ(fb.instance.at<int>(v, u), inside ? 3 : kNoInstance) << "pixel (" << u << ", " << v << ")";
    }
}

// depth_m is the camera z of a plane: constant for a fronto-parallel plane, the ray-plane
// intersection for a tilted one.
TEST(Renderer, MetricDepthOfPlanes) {
  const Camera cam = TestCamera(160, 120);
  for (int tilted = 0; tilted < 2; ++tilted) {
    // Plane n . x_cam = d in camera coordinates.
    const Eigen::Vector3d n = tilted ? Eigen::Vector3d(0.3, -0.4, 1.0).normalized() : Eigen::Vector3d::UnitZ();
    const double d = 3.25;
    const Eigen::Vector3d c0 = n * d;
    const Eigen::Vector3d a = n.unitOrthogonal() * 20.0, b = n.cross(n.unitOrthogonal()) * 20.0;
    Mesh m;
    m.vertices_world.resize(4, 3);
    const Eigen::Vector3d corners[4] = {c0 - a - b, c0 + a - b, c0 + a + b, c0 - a + b};
    for (int i = 0; i < 4; ++i) m.vertices_world.row(i) = (cam.R().transpose() * (corners[i] - cam.t())).transpose();
    m.faces.resize(2, 3);
    m.faces << 0, 1, 2, 0, 2, 3;
    m.two_sided = true;
    Scene s = EmptyScene();
    s.meshes.push_back(m);
    const FrameBuffers fb = SharedRenderer().RenderFrame(s, cam);
    const Eigen::Matrix3d Kinv = cam.K.inverse();
    double worst = 0;
    for (int v = 0; v < fb.depth_m.rows; ++v)
      for (int u = 0; u < fb.depth_m.cols; ++u) {
        const Eigen::Vector3d ray = Kinv * Eigen::Vector3d(u, v, 1.0);
        const double z = d / n.dot(ray);
        worst = std::max(worst, std::abs(fb.depth_m.at<float>(v, u) - z));
      }
    EXPECT_LT(worst, 1e-4 * 5) << (tilted ? "tilted" : "fronto-parallel") << " plane";
  }
}

// Two bodies and a box in front of the second: ids where each is seen, the box occludes.
TEST(Renderer, InstanceIdsOfTwoBodiesAndABox) {
  Camera cam;
  cam.width = 200;
  cam.height = 150;
  cam.K = CenteredIntrinsics(180.0, cam.width, cam.height);
  cam.cam_from_world = LookAt(Eigen::Vector3d(0.5, -4.0, 1.0), Eigen::Vector3d(0.5, 0.0, 0.9));
  Scene s;  // with the default checker ground (instance kNoInstance)
  JointMat pose = JointMat::Zero();
  s.meshes.push_back(test::PosedBody(pose, -M_PI / 2, Eigen::Vector3d(-0.3, 0.0, 0.94), 1, PersonColor(0)));
  s.meshes.push_back(test::PosedBody(pose, -M_PI / 2, Eigen::Vector3d(1.3, 0.3, 0.94), 2, PersonColor(1)));
  Mesh box = BoxMesh(Eigen::Vector3d(0.9, -1.0, 0.0), Eigen::Vector3d(1.7, -0.6, 1.15));
  box.instance_id = 7;
  s.meshes.push_back(box);
  const FrameBuffers fb = SharedRenderer().RenderFrame(s, cam);
  DumpForViewing(fb, "instances");
  const auto id_at = [&](const Eigen::Vector3d& x) {
    const Eigen::Vector2d p = ProjectToPixel(cam, x);
    return fb.instance.at<int>(static_cast<int>(std::lround(p.y())), static_cast<int>(std::lround(p.x())));
  };
  const BodyPoser poser(DefaultBodyModel(), Eigen::VectorXd::Zero(0));
  JointMat p0 = pose;
  p0.row(0) = test::UprightRootOrient(-M_PI / 2).transpose();
  const JointMat j1 = poser.Joints(p0, Eigen::Vector3d(-0.3, 0.0, 0.94));
  const JointMat j2 = poser.Joints(p0, Eigen::Vector3d(1.3, 0.3, 0.94));
  EXPECT_EQ(id_at(j1.row(0).transpose()), 1);   // pelvis of body 1
  EXPECT_EQ(id_at(j1.row(15).transpose()), 1);  // head of body 1
  EXPECT_EQ(id_at(j2.row(15).transpose()), 2);  // head of body 2 above the box
  EXPECT_EQ(id_at(j2.row(0).transpose()), 7);   // pelvis of body 2 behind the box
  EXPECT_EQ(id_at(Eigen::Vector3d(1.3, -1.0, 0.45)), 7);
  EXPECT_EQ(fb.instance.at<int>(0, 0), kNoInstance);  // sky
  // The box's front face (y = -1.0) is what depth_m sees, not its back face.
  const Eigen::Vector3d front(1.3, -1.0, 0.45);
  const Eigen::Vector2d pf = ProjectToPixel(cam, front);
  const double zf = (cam.R() * front + cam.t()).z();
  EXPECT_NEAR(fb.depth_m.at<float>(static_cast<int>(std::lround(pf.y())), static_cast<int>(std::lround(pf.x()))), zf, 0.02);
  int n1 = 0, n2 = 0, nbox = 0;
  for (int v = 0; v < fb.instance.rows; ++v)
    for (int u = 0; u < fb.instance.cols; ++u) {
      const int id = fb.instance.at<int>(v, u);
      n1 += id == 1;
      n2 += id == 2;
      nbox += id == 7;
    }
  EXPECT_GT(n1, 1000);
  EXPECT_GT(nbox, 500);
  EXPECT_GT(n2, 100);
  EXPECT_LT(n2, n1);  // partly hidden (and farther)
  // Ground pixels have depth but no instance.
  const Eigen::Vector2d g = ProjectToPixel(cam, Eigen::Vector3d(-1.5, 1.0, 0.0));
  const int gu = static_cast<int>(std::lround(g.x())), gv = static_cast<int>(std::lround(g.y()));
  EXPECT_EQ(fb.instance.at<int>(gv, gu), kNoInstance);
  EXPECT_GT(fb.depth_m.at<float>(gv, gu), 1.0f);
}

// A half-transparent body over a red background image: its pixels mix both colours and it
// writes neither depth nor instance; the uncovered background is copied exactly.
TEST(Renderer, TransparentBodyOverBackgroundImage) {
  Camera cam;
  cam.width = 120;
  cam.height = 160;
  cam.K = CenteredIntrinsics(200.0, cam.width, cam.height);
  cam.cam_from_world = LookAt(Eigen::Vector3d(4.0, 0.0, 0.9), Eigen::Vector3d(0.0, 0.0, 0.85));
  Scene s = EmptyScene();
  s.background_bgr = cv::Mat(cam.height, cam.width, CV_8UC3, cv::Scalar(0, 0, 255));
  for (int v = 0; v < 10; ++v) s.background_bgr.at<cv::Vec3b>(v, 5) = cv::Vec3b(10, 20, 30);
  s.meshes.push_back(test::PosedBody(JointMat::Zero(), 0.0, Eigen::Vector3d(0, 0, 0.94), 4, Eigen::Vector3d(0.2, 0.9, 0.2)));
  const FrameBuffers opaque = SharedRenderer().RenderFrame(s, cam);
  s.meshes[0].alpha = 0.5;
  const FrameBuffers ghost = SharedRenderer().RenderFrame(s, cam);
  DumpForViewing(ghost, "ghost");
  const Eigen::Vector2d p = ProjectToPixel(cam, Eigen::Vector3d(0.0, 0.0, 1.2));  // the belly
  const int u = static_cast<int>(std::lround(p.x())), v = static_cast<int>(std::lround(p.y()));
  const cv::Vec3b o = opaque.bgr.at<cv::Vec3b>(v, u), g = ghost.bgr.at<cv::Vec3b>(v, u);
  EXPECT_EQ(opaque.instance.at<int>(v, u), 4);
  EXPECT_LT(o[2], 120);  // opaque green-ish body: little red
  EXPECT_NEAR(g[2], 0.5 * o[2] + 0.5 * 255, 3);
  EXPECT_NEAR(g[1], 0.5 * o[1], 3);
  EXPECT_EQ(ghost.instance.at<int>(v, u), kNoInstance);
  EXPECT_EQ(ghost.depth_m.at<float>(v, u), 0.0f);
  EXPECT_EQ(ghost.bgr.at<cv::Vec3b>(3, 5), cv::Vec3b(10, 20, 30));
  EXPECT_EQ(ghost.bgr.at<cv::Vec3b>(3, 0), cv::Vec3b(0, 0, 255));
}

TEST(Renderer, RejectsBadInput) {
  Scene s = EmptyScene();
  Mesh m = BoxMesh(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones());
  m.faces(3, 1) = 99;
  s.meshes.push_back(m);
  Camera cam = TestCamera(32, 24);
  try {
    SharedRenderer().RenderFrame(s, cam);
    FAIL() << "no error for a bad face index";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("meshes[0].faces[3][1]"), std::string::npos) << e.what();
  }
  cam.width = 0;
  EXPECT_THROW(SharedRenderer().RenderFrame(EmptyScene(), cam), Error);
}

TEST(Renderer, VertexNormalsOfABoxPointOutwards) {
  const Mesh box = BoxMesh(Eigen::Vector3d(-1, -2, -3), Eigen::Vector3d(1, 2, 3));
  const RowMatX3d n = VertexNormals(box.vertices_world, box.faces);
  for (Eigen::Index i = 0; i < n.rows(); ++i) {
    EXPECT_NEAR(n.row(i).norm(), 1.0, 1e-12);
    // Flat sides: each normal is an axis, pointing away from the centre.
    EXPECT_GT(n.row(i).dot(box.vertices_world.row(i)), 0.9);
    EXPECT_NEAR(n.row(i).cwiseAbs().maxCoeff(), 1.0, 1e-12);
  }
}

// ---------------------------------------------------------------- golden images
Scene GoldenScene(bool room) {
  Scene s;
  JointMat pose = JointMat::Zero();
  pose(16, 2) = -1.1;  // arms down
  pose(17, 2) = 1.1;
  pose(4, 0) = 0.4;    // one knee bent
  s.meshes.push_back(test::PosedBody(pose, -2.2, Eigen::Vector3d(-0.3, 0.2, 0.94), 1, PersonColor(0)));
  if (room) {
    SceneObject o;
    o.scene = LoadGltfScene(std::string(GLAMR_SOURCE_DIR) + "/scenes/assets/box_room.gltf");
    o.instance_id = 9;
    s.objects.push_back(o);
    s.ground.pattern = GroundPattern::kNone;
    Mesh ghost = test::PosedBody(pose, -1.0, Eigen::Vector3d(0.8, 1.0, 0.94), 2, PersonColor(1));
    ghost.alpha = 0.45;
    s.meshes.push_back(ghost);
  } else {
    s.ground.pattern = GroundPattern::kChecker;
  }
  return s;
}

Camera GoldenCamera() {
  Camera c;
  c.width = 160;
  c.height = 120;
  c.K = CenteredIntrinsics(FocalFromVerticalFov(60.0, c.height), c.width, c.height);
  c.cam_from_world = LookAt(Eigen::Vector3d(2.0, -2.0, 1.6), Eigen::Vector3d(-0.1, 0.6, 0.9));
  return c;
}

// Compares with tests/render/golden/NAME.png; GLAMR_UPDATE_GOLDEN=1 rewrites it instead.
void ExpectMatchesGolden(const cv::Mat& img, const std::string& name) {
  const std::string path = std::string(GLAMR_SOURCE_DIR) + "/tests/render/golden/" + name + ".png";
  const char* update = std::getenv("GLAMR_UPDATE_GOLDEN");
  if (update && std::string(update) == "1") {
    WritePng(path, img);
    GTEST_SKIP() << "rewrote " << path;
  }
  const cv::Mat golden = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_FALSE(golden.empty()) << path << " is missing (run with GLAMR_UPDATE_GOLDEN=1)";
  ASSERT_EQ(golden.size(), img.size());
  cv::Mat diff;
  cv::absdiff(golden, img, diff);
  diff = diff.reshape(1);
  const double mean = cv::mean(diff)[0];
  const double big = cv::countNonZero(diff > 24) / static_cast<double>(diff.total());
  // Drivers differ by a few levels and along edges; a wrong pose, colour or camera moves far more.
  EXPECT_LT(mean, 1.5) << name;
  EXPECT_LT(big, 0.01) << name;
  if (mean >= 1.5 || big >= 0.01) WritePng(test::TempDir("golden") + "/" + name + ".png", img);
}

TEST(RendererGolden, BodyOnCheckerGround) {
  const FrameBuffers fb = SharedRenderer().RenderFrame(GoldenScene(false), GoldenCamera());
  ExpectMatchesGolden(fb.bgr, "body_checker");
}

TEST(RendererGolden, GltfRoomWithTransparentBody) {
  const FrameBuffers fb = SharedRenderer().RenderFrame(GoldenScene(true), GoldenCamera());
  DumpForViewing(fb, "room");
  ExpectMatchesGolden(fb.bgr, "room_ghost");
  // The room is instance 9 (its left wall here); the transparent body has no pixels of its own.
  const Eigen::Vector2d wall = ProjectToPixel(GoldenCamera(), Eigen::Vector3d(-2.99, 0.0, 1.2));
  EXPECT_EQ(fb.instance.at<int>(static_cast<int>(std::lround(wall.y())), static_cast<int>(std::lround(wall.x()))), 9);
  EXPECT_EQ(cv::countNonZero(fb.instance == 2), 0);
  EXPECT_GT(cv::countNonZero(fb.instance == 1), 200);
}

// The golden must also detect change: a moved camera differs clearly.
TEST(RendererGolden, ToleranceRejectsAMovedCamera) {
  Camera c = GoldenCamera();
  c.cam_from_world = LookAt(Eigen::Vector3d(2.15, -1.85, 1.6), Eigen::Vector3d(-0.1, 0.6, 0.9));
  const FrameBuffers a = SharedRenderer().RenderFrame(GoldenScene(false), GoldenCamera());
  const FrameBuffers b = SharedRenderer().RenderFrame(GoldenScene(false), c);
  cv::Mat diff;
  cv::absdiff(a.bgr, b.bgr, diff);
  EXPECT_GT(cv::mean(diff.reshape(1))[0], 1.5);
}

// The other backend, when this machine has it, renders the same image.
TEST(RendererBackends, OsmesaAndEglAgree) {
  std::unique_ptr<Renderer> osmesa, egl;
  try {
    osmesa = std::make_unique<Renderer>(RendererOptions{Backend::kOsmesa, false});
    egl = std::make_unique<Renderer>(RendererOptions{Backend::kEgl, false});
  } catch (const Error& e) {
    GTEST_SKIP() << "both backends are needed: " << e.what();
  }
  const FrameBuffers a = osmesa->RenderFrame(GoldenScene(true), GoldenCamera());
  const FrameBuffers b = egl->RenderFrame(GoldenScene(true), GoldenCamera());
  cv::Mat diff;
  cv::absdiff(a.bgr, b.bgr, diff);
  EXPECT_LT(cv::mean(diff.reshape(1))[0], 1.0);
  EXPECT_EQ(cv::countNonZero(a.instance != b.instance), 0);
}

}  // namespace
}  // namespace glamr::render
