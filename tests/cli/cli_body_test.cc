// End-to-end tests of the glamr binary's body commands and its error handling.
#include <gtest/gtest.h>

#include <filesystem>

#include "src/core/fs.h"
#include "tests/test_util.h"

namespace glamr {
namespace {

std::string Glamr(const std::string& args, int* rc) {
  std::string out;
  *rc = test::RunCommand(test::GlamrBinary() + " " + args, &out);
  return out;
}

TEST(Cli, HelpAndVersion) {
  int rc = 0;
  std::string out = Glamr("--help", &rc);
  EXPECT_EQ(rc, 0);
  EXPECT_NE(out.find("body"), std::string::npos) << out;
  out = Glamr("--version", &rc);
  EXPECT_EQ(rc, 0);
  EXPECT_NE(out.find("glamr 0."), std::string::npos) << out;
  out = Glamr("no-such-command", &rc);
  EXPECT_NE(rc, 0);
}

TEST(Cli, BodyExportIsReadableByNumpy) {
  const std::string dir = test::TempDir("cli-body");
  int rc = 0;
  std::string out = Glamr("body export --out " + dir + "/body.npz", &rc);
  ASSERT_EQ(rc, 0) << out;
  out = Glamr("body info " + dir + "/body.npz", &rc);
  EXPECT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("closed mesh      yes"), std::string::npos) << out;
  EXPECT_NE(out.find("consistency      ok"), std::string::npos) << out;
  const std::string py = test::PythonWithNumpy();
  if (py.empty()) GTEST_SKIP() << "python3 with numpy not installed (scripts/install-deps.sh installs python3-numpy)";
  AtomicWriteFile(dir + "/check.py", R"PY(
import numpy as np, sys
z = np.load(sys.argv[1])
n = z["v_template"].shape[0]
assert 5000 <= n <= 10000, n
assert z["v_template"].shape == (n, 3)
assert z["shapedirs"].shape == (n, 3, 10)
assert z["posedirs"].shape == (n, 3, 207)
assert z["J_regressor"].shape == (24, n)
assert z["weights"].shape == (n, 24)
assert z["kintree_table"].shape == (2, 24)
assert z["f"].shape[1] == 3 and z["f"].max() < n
assert np.allclose(z["weights"].sum(1), 1)
assert list(z["kintree_table"][0][1:]) == [0,0,0,1,2,3,4,5,6,7,8,9,9,9,12,13,14,16,17,18,19,20,21]
j = z["J_regressor"] @ z["v_template"]
assert abs(j[0]).max() < 1e-9
print("ok", n)
)PY");
  ASSERT_EQ(test::RunCommand(py + " " + dir + "/check.py " + dir + "/body.npz", &out), 0) << out;
}

TEST(Cli, BodyExportPosedObj) {
  const std::string dir = test::TempDir("cli-obj");
  int rc = 0;
  std::string out = Glamr("body export --obj " + dir + "/posed.obj --beta 1,0,-0.5 --pose L_knee:1.2,0,0 --pose 16:0,0,-1", &rc);
  ASSERT_EQ(rc, 0) << out;
  const std::string obj = ReadFileText(dir + "/posed.obj");
  EXPECT_GT(std::count(obj.begin(), obj.end(), '\n'), 15000);
  EXPECT_EQ(obj.find("v "), obj.find('\n') + 1);
}

TEST(Cli, BadArgumentsNameTheProblem) {
  const std::string dir = test::TempDir("cli-bad");
  int rc = 0;
  std::string out = Glamr("body export --obj " + dir + "/a.obj --pose L_kneee:1,0,0", &rc);
  EXPECT_EQ(rc, 1);
  EXPECT_NE(out.find("unknown joint 'L_kneee'"), std::string::npos) << out;
  out = Glamr("body export --obj " + dir + "/a.obj --beta 1,x", &rc);
  EXPECT_EQ(rc, 1);
  EXPECT_NE(out.find("'x' is not a number"), std::string::npos) << out;
  out = Glamr("body export --obj " + dir + "/a.obj --beta 1,2,3,4,5,6,7,8,9,10,11", &rc);
  EXPECT_EQ(rc, 1);
  EXPECT_NE(out.find("11 betas"), std::string::npos) << out;
  out = Glamr("body info " + dir + "/missing.npz", &rc);
  EXPECT_EQ(rc, 1);
  EXPECT_NE(out.find("missing.npz"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir + "/a.obj"));
}

}  // namespace
}  // namespace glamr
