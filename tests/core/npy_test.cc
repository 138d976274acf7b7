#include "src/core/npy.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "src/core/error.h"
#include "src/core/fs.h"
#include "tests/test_util.h"

namespace glamr {
namespace {

NpzMap Sample() {
  NpzMap m;
  m["f4"] = NdArray::From<float>({2, 3}, {1.5f, -2.f, 3.25f, 0.f, 1e-7f, 7.f});
  m["f8"] = NdArray::From<double>({3}, {1.0 / 3.0, -2.5e300, 0.0});
  m["i4"] = NdArray::From<int32_t>({2, 2}, {-1, 2, 2147483647, -2147483647 - 1});
  m["i8"] = NdArray::From<int64_t>({1}, {-9000000000000LL});
  m["u1"] = NdArray::From<uint8_t>({4}, {0, 1, 128, 255});
  m["b1"] = NdArray::From<bool>({3}, {true, false, true});
  m["scalar"] = NdArray::From<double>({}, {42.0});
  m["empty"] = NdArray::From<float>({0, 3}, {});
  m["text"] = NdArray::FromString("CMU · licence");
  return m;
}

void ExpectSame(const NpzMap& a, const NpzMap& b) {
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [k, v] : a) {
    ASSERT_TRUE(b.count(k)) << k;
    EXPECT_EQ(v.dtype, b.at(k).dtype) << k;
    EXPECT_EQ(v.shape, b.at(k).shape) << k;
    EXPECT_EQ(v.bytes, b.at(k).bytes) << k;
  }
}

TEST(Npy, RoundTripEveryDtype) {
  const std::string dir = test::TempDir("npy");
  for (const auto& [k, v] : Sample()) {
    WriteNpy(dir + "/" + k + ".npy", v);
    const NdArray r = ReadNpy(dir + "/" + k + ".npy");
    EXPECT_EQ(r.dtype, v.dtype) << k;
    EXPECT_EQ(r.shape, v.shape) << k;
    EXPECT_EQ(r.bytes, v.bytes) << k;
  }
  EXPECT_EQ(ReadNpy(dir + "/text.npy").AsString(), "CMU · licence");
  EXPECT_EQ(ReadNpy(dir + "/i4.npy").As<double>()[2], 2147483647.0);
}

TEST(Npz, StoredAndDeflatedRoundTrip) {
  const std::string dir = test::TempDir("npz");
  for (bool compress : {false, true}) {
    const std::string p = dir + (compress ? "/c.npz" : "/s.npz");
    WriteNpz(p, Sample(), {compress});
    ExpectSame(Sample(), ReadNpz(p));
  }
  // Deflate actually compresses a compressible array.
  NpzMap big;
  big["zeros"] = NdArray::From<double>({10000}, std::vector<double>(10000, 0.0));
  WriteNpz(dir + "/zc.npz", big, {true});
  WriteNpz(dir + "/zs.npz", big, {false});
  EXPECT_LT(std::filesystem::file_size(dir + "/zc.npz") * 10, std::filesystem::file_size(dir + "/zs.npz"));
}

TEST(Npz, SameArraysGiveSameBytes) {
  const std::string dir = test::TempDir("npzdet");
  WriteNpz(dir + "/a.npz", Sample());
  WriteNpz(dir + "/b.npz", Sample());
  EXPECT_EQ(ReadFileBytes(dir + "/a.npz"), ReadFileBytes(dir + "/b.npz"));
}

TEST(Npz, ReadsLazilyAndNamesMissingMembers) {
  const std::string dir = test::TempDir("npzlazy");
  WriteNpz(dir + "/a.npz", Sample());
  NpzReader r(dir + "/a.npz");
  EXPECT_TRUE(r.Has("f8"));
  EXPECT_FALSE(r.Has("nope"));
  try {
    r.Get("nope");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("nope"), std::string::npos);
  }
}

void ExpectError(const std::function<void()>& fn, const std::string& needle) {
  try {
    fn();
    FAIL() << "no error; expected one containing '" << needle << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(Npy, BadFilesGiveClearErrors) {
  const std::string dir = test::TempDir("npybad");
  const std::vector<uint8_t> good = SerializeNpy(NdArray::From<double>({4, 4}, std::vector<double>(16, 1.0)));
  // Truncated data.
  std::vector<uint8_t> cut(good.begin(), good.end() - 9);
  ExpectError([&] { ParseNpy(cut, "cut.npy"); }, "truncated");
  // Truncated header.
  std::vector<uint8_t> head(good.begin(), good.begin() + 20);
  ExpectError([&] { ParseNpy(head, "head.npy"); }, "truncated");
  // Wrong magic.
  std::vector<uint8_t> magic = good;
  magic[1] = 'X';
  ExpectError([&] { ParseNpy(magic, "magic.npy"); }, "wrong magic");
  ExpectError([&] { ParseNpy({1, 2, 3}, "tiny.npy"); }, "tiny.npy");
  // Unsupported dtype and Fortran order, written as numpy would.
  auto with_header = [&](const std::string& dict) {
    std::string h = dict;
    while ((10 + h.size() + 1) % 64) h.push_back(' ');
    h.push_back('\n');
    std::string raw = std::string("\x93NUMPY\x01\x00", 8);
    raw.push_back(static_cast<char>(h.size()));
    raw.push_back('\0');
    raw += h;
    raw.append(128, '\0');
    return std::vector<uint8_t>(raw.begin(), raw.end());
  };
  ExpectError([&] { ParseNpy(with_header("{'descr': '<c16', 'fortran_order': False, 'shape': (2,), }"), "c.npy"); },
              "unsupported dtype '<c16'");
  ExpectError([&] { ParseNpy(with_header("{'descr': '>f8', 'fortran_order': False, 'shape': (2,), }"), "be.npy"); },
              "unsupported dtype");
  ExpectError([&] { ParseNpy(with_header("{'descr': '<f8', 'fortran_order': True, 'shape': (2, 2), }"), "f.npy"); },
              "Fortran");
  ExpectError([&] { ParseNpy(with_header("{'descr': '|O', 'fortran_order': False, 'shape': (2,), }"), "o.npy"); },
              "unsupported dtype");
  ExpectError([&] { ReadNpy(dir + "/missing.npy"); }, "missing.npy");
}

TEST(Npz, BadArchivesGiveClearErrors) {
  const std::string dir = test::TempDir("npzbad");
  WriteNpz(dir + "/a.npz", Sample());
  std::vector<uint8_t> bytes = ReadFileBytes(dir + "/a.npz");
  bytes.resize(bytes.size() / 2);
  AtomicWriteFile(dir + "/half.npz", bytes.data(), bytes.size());
  ExpectError([&] { ReadNpz(dir + "/half.npz"); }, "half.npz");
  AtomicWriteFile(dir + "/text.npz", std::string("not a zip at all"));
  ExpectError([&] { ReadNpz(dir + "/text.npz"); }, "not a valid .npz");
  ExpectError([&] { ReadNpz(dir + "/none.npz"); }, "none.npz");
}

TEST(Npz, NumpyReadsOursAndWeReadNumpys) {
  const std::string py = test::PythonWithNumpy();
  if (py.empty()) GTEST_SKIP() << "python3 with numpy not installed (scripts/install-deps.sh installs python3-numpy)";
  const std::string dir = test::TempDir("npzpy");
  WriteNpz(dir + "/ours.npz", Sample(), {true});
  WriteNpz(dir + "/ours_stored.npz", Sample(), {false});
  const std::string script = dir + "/check.py";
  AtomicWriteFile(script, R"PY(
import numpy as np, sys
d = sys.argv[1]
for name in ("ours.npz", "ours_stored.npz"):
    z = np.load(d + "/" + name)
    assert z["f4"].dtype == np.float32 and z["f4"].shape == (2, 3) and z["f4"][0, 2] == 3.25
    assert z["f8"].dtype == np.float64 and abs(z["f8"][0] - 1/3) < 1e-16 and z["f8"][1] == -2.5e300
    assert z["i4"].dtype == np.int32 and z["i4"][1, 1] == -2**31
    assert z["i8"][0] == -9000000000000 and z["u1"].dtype == np.uint8 and z["u1"][3] == 255
    assert z["b1"].dtype == np.bool_ and list(z["b1"]) == [True, False, True]
    assert z["scalar"].shape == () and z["scalar"] == 42
    assert z["empty"].shape == (0, 3)
    assert str(z["text"]) == "CMU \u00b7 licence"
np.savez_compressed(d + "/np_c.npz", a=np.arange(12, dtype=np.float32).reshape(3, 4), b=np.array([True, False]),
                    c=np.array([[1, 2], [3, 4]], dtype=np.int64), s=np.array("hello"))
np.savez(d + "/np_s.npz", a=np.linspace(0, 1, 5), u=np.arange(3, dtype=np.uint8))
np.save(d + "/np.npy", np.arange(6, dtype=np.int32).reshape(2, 3))
np.save(d + "/np_f.npy", np.asfortranarray(np.ones((3, 2))))
print("ok")
)PY");
  std::string out;
  ASSERT_EQ(test::RunCommand(py + " " + script + " " + dir, &out), 0) << out;
  const NpzMap c = ReadNpz(dir + "/np_c.npz");
  EXPECT_EQ(c.at("a").shape, (std::vector<int64_t>{3, 4}));
  EXPECT_EQ(c.at("a").As<float>()[11], 11.f);
  EXPECT_EQ(c.at("b").As<bool>(), (std::vector<bool>{true, false}));
  EXPECT_EQ(c.at("c").As<int64_t>()[3], 4);
  EXPECT_EQ(c.at("s").AsString(), "hello");
  const NpzMap s = ReadNpz(dir + "/np_s.npz");
  EXPECT_DOUBLE_EQ(s.at("a").As<double>()[4], 1.0);
  EXPECT_EQ(s.at("u").dtype, DType::kUInt8);
  EXPECT_EQ(ReadNpy(dir + "/np.npy").As<int32_t>()[5], 5);
  ExpectError([&] { ReadNpy(dir + "/np_f.npy"); }, "Fortran");
}

TEST(NdArray, ToMatricesXdSplitsTheLeadingDimension) {
  // (2, 3, 2, 2): two 3 x 4 matrices, element (i, r, c) = 100 i + 10 r + c.
  std::vector<double> v;
  for (int i = 0; i < 2; ++i)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) v.push_back(100 * i + 10 * r + c);
  const std::vector<Eigen::MatrixXd> m = NdArray::From<double>({2, 3, 2, 2}, v).ToMatricesXd();
  ASSERT_EQ(m.size(), 2u);
  ASSERT_EQ(m[1].rows(), 3);
  ASSERT_EQ(m[1].cols(), 4);
  EXPECT_EQ(m[1](2, 3), 123.0);
  EXPECT_EQ(m[0](1, 0), 10.0);
  EXPECT_THROW(NdArray::From<double>({3}, {1, 2, 3}).ToMatricesXd(), Error);
}

}  // namespace
}  // namespace glamr
