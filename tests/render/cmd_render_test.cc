// `glamr render motion` end to end through the built binary.
#include <gtest/gtest.h>

#include <filesystem>

#include "src/motion/clip_io.h"
#include "tests/render/render_test_util.h"
#include "tests/test_util.h"

namespace glamr {
namespace {

TEST(CmdRender, MotionClipToMp4AndPngs) {
  const std::string dir = test::TempDir("cmd-render");
  WriteClipNpz(test::TestWalkClip(20), dir + "/walk.npz");
  std::string out;
  const std::string cmd = test::GlamrBinary() + " render motion " + dir + "/walk.npz --out " + dir +
                          "/walk.mp4 --png-dir " + dir + "/png --width 160 --height 120 --max-frames 6";
  ASSERT_EQ(test::RunCommand(cmd, &out), 0) << out;
  EXPECT_NE(out.find("GL_RENDERER"), std::string::npos) << out;  // logged once
  EXPECT_TRUE(std::filesystem::exists(dir + "/png/frame_00005.png"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/png/frame_00006.png"));
  if (test::RunCommand("ffprobe -version", nullptr) == 0) {
    std::string probe;
    ASSERT_EQ(test::RunCommand("ffprobe -v error -select_streams v:0 -show_entries stream=codec_name,width -of csv=p=0 " +
                                   dir + "/walk.mp4", &probe), 0);
    EXPECT_EQ(probe.substr(0, 9), "h264,160\n");
  }
}

TEST(CmdRender, ProceduralMotion) {
  const std::string dir = test::TempDir("cmd-render-proc");
  std::string out;
  ASSERT_EQ(test::RunCommand(test::GlamrBinary() + " render motion --procedural 3 --duration 1 --png-dir " + dir +
                                 " --width 96 --height 64 --quiet", &out), 0) << out;
  EXPECT_TRUE(std::filesystem::exists(dir + "/frame_00029.png"));
}

// $GLAMR_GL_BACKEND picks the backend under --backend auto; the log names the one in use.
TEST(CmdRender, BackendFromEnvironment) {
  const std::string dir = test::TempDir("cmd-render-env");
  std::string out;
  for (const std::string b : {"osmesa", "egl"}) {
    const int rc = test::RunCommand("GLAMR_GL_BACKEND=" + b + " " + test::GlamrBinary() +
                                        " render motion --procedural 2 --duration 0.2 --png-dir " + dir + " --width 64 --height 48",
                                    &out);
    if (rc != 0 && out.find("no off-screen OpenGL") != std::string::npos) {
      std::printf("backend %s unavailable here: %s\n", b.c_str(), out.c_str());
      continue;
    }
    ASSERT_EQ(rc, 0) << out;
    EXPECT_NE(out.find("render: " + b + " context"), std::string::npos) << out;
  }
  EXPECT_EQ(test::RunCommand("GLAMR_GL_BACKEND=vulkan " + test::GlamrBinary() + " render motion --procedural 2 --duration 0.2 --png-dir " +
                                 dir, &out), 1);
  EXPECT_NE(out.find("$GLAMR_GL_BACKEND"), std::string::npos) << out;
}

TEST(CmdRender, BadInputFailsWithAClearMessage) {
  const std::string dir = test::TempDir("cmd-render-bad");
  std::string out;
  EXPECT_EQ(test::RunCommand(test::GlamrBinary() + " render motion " + dir + "/nope.npz --out " + dir + "/x.mp4", &out), 1);
  EXPECT_NE(out.find("nope.npz"), std::string::npos) << out;
  EXPECT_EQ(test::RunCommand(test::GlamrBinary() + " render motion --procedural 1 --out " + dir + "/x.mp4 --backend vk", &out), 1);
  EXPECT_NE(out.find("--backend"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir + "/x.mp4"));
}

}  // namespace
}  // namespace glamr
