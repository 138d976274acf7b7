// Body model files with NaN, and faces naming vertices that do not exist, are errors naming
// the file and field (not "consistency ok" and an OBJ of NaN vertices).
#include <gtest/gtest.h>

#include <cmath>

#include "src/body/body_io.h"
#include "src/body/body_model.h"
#include "src/body/default_body.h"
#include "src/core/npy.h"
#include "tests/test_util.h"

namespace glamr {
namespace {

TEST(ValidateBody, NaNInAnyArrayIsAProblem) {
  BodyModel m = DefaultBodyModel();
  EXPECT_TRUE(CheckBodyModel(m).empty());
  m.v_template(10, 1) = NAN;
  const std::vector<std::string> p = CheckBodyModel(m);
  ASSERT_FALSE(p.empty());
  EXPECT_NE(p[0].find("v_template: element (10, 1) is nan"), std::string::npos) << p[0];
  m = DefaultBodyModel();
  m.shapedirs(4, 2) = INFINITY;
  ASSERT_FALSE(CheckBodyModel(m).empty());
  EXPECT_NE(CheckBodyModel(m)[0].find("shapedirs: element (4, 2) is inf"), std::string::npos);
}

TEST(ValidateBody, NaNTemplateAndBadFacesInAFileAreNamed) {
  const std::string dir = test::TempDir("validate-body");
  SaveBodyModelNpz(DefaultBodyModel(), dir + "/body.npz");
  NpzMap m = ReadNpz(dir + "/body.npz");
  std::vector<double> v = m["v_template"].As<double>();
  v[3 * 5] = NAN;
  NpzMap nan = m;
  nan["v_template"] = NdArray::From<double>(m["v_template"].shape, v);
  WriteNpz(dir + "/nan.npz", nan);
  std::string e = test::ErrorOf([&] { LoadBodyModelNpz(dir + "/nan.npz"); });
  EXPECT_NE(e.find(dir + "/nan.npz: inconsistent body model: v_template: element (5, 0) is nan"), std::string::npos) << e;
  std::vector<int64_t> f = m["f"].As<int64_t>();
  f[7] = int64_t(1) << 40;
  NpzMap faces = m;
  faces["f"] = NdArray::From<int64_t>(m["f"].shape, f);
  WriteNpz(dir + "/faces.npz", faces);
  e = test::ErrorOf([&] { LoadBodyModelNpz(dir + "/faces.npz"); });
  EXPECT_NE(e.find("field 'f': face 2 names vertex 1099511627776"), std::string::npos) << e;
}

// Face indices saved as floats with fractions were truncated silently ("consistency ok").
TEST(ValidateBody, FractionalFaceIndicesAreNamed) {
  const std::string dir = test::TempDir("validate-body-ffloat");
  SaveBodyModelNpz(DefaultBodyModel(), dir + "/body.npz");
  NpzMap m = ReadNpz(dir + "/body.npz");
  std::vector<double> f = m["f"].As<double>();
  NpzMap whole = m;
  whole["f"] = NdArray::From<double>(m["f"].shape, f);  // whole numbers as floats are fine
  WriteNpz(dir + "/whole.npz", whole);
  EXPECT_EQ(test::ErrorOf([&] { LoadBodyModelNpz(dir + "/whole.npz"); }), "");
  f[7] += 0.5;
  NpzMap frac = m;
  frac["f"] = NdArray::From<double>(m["f"].shape, f);
  WriteNpz(dir + "/frac.npz", frac);
  const std::string e = test::ErrorOf([&] { LoadBodyModelNpz(dir + "/frac.npz"); });
  EXPECT_NE(e.find(dir + "/frac.npz: field 'f': face 2 names vertex "), std::string::npos) << e;
  EXPECT_NE(e.find(", not a whole number"), std::string::npos) << e;
}

}  // namespace
}  // namespace glamr
