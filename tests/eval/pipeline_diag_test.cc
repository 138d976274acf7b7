#include "eval/pipeline_diag.h"

#include <gtest/gtest.h>

#include <cmath>

#include "src/core/error.h"
#include "src/core/npy.h"
#include "src/core/rotation.h"
#include "src/motion/ego_trajectory.h"
#include "tests/test_util.h"

namespace glamr::eval {
namespace {

// A person walking along a quarter circle of radius 3 m at 1 m/s (heading = direction of travel).
void Arc(int T, Eigen::MatrixXd* pos, Eigen::MatrixXd* orient) {
  pos->resize(T, 3);
  orient->resize(T, 3);
  for (int t = 0; t < T; ++t) {
    const double a = (1.0 / 3.0) * t / 30.0;  // angle along the circle, rad
    pos->row(t) << 3 * std::sin(a), 3 - 3 * std::cos(a), 0.9;
    orient->row(t) = rot::QuatToAxisAngle<double>(rot::QuatMul<double>(rot::QuatFromHeading<double>(a), BaseOrientation())).transpose();
  }
}

SequenceTruth Truth(int T) {
  SequenceTruth s;
  s.name = "seq_0000";
  s.fps = 30;
  s.num_people = 1;
  s.num_frames = T;
  WorldMotion m;
  Arc(T, &m.root_world, &m.root_orient);
  s.people.push_back(m);
  return s;
}

void WriteResult(const std::string& path, const Eigen::MatrixXd& init_p, const Eigen::MatrixXd& init_o, const Eigen::MatrixXd& p,
                 const Eigen::MatrixXd& o) {
  auto arr = [](const Eigen::MatrixXd& m) {
    NdArray a = NdArray::FromMatrix<double>(m);
    a.shape = {1, m.rows(), 3};
    return a;
  };
  NpzMap r;
  r["init_root_world"] = arr(init_p);
  r["init_root_orient"] = arr(init_o);
  r["root_world"] = arr(p);
  r["root_orient"] = arr(o);
  WriteNpz(path, r);
}

TEST(PipelineDiag, ExactAndKnownErrors) {
  const int T = 90;
  const SequenceTruth truth = Truth(T);
  const std::string dir = test::TempDir("diag");
  // Final = the truth moved and turned as a whole (the alignment removes it); initial = a
  // person standing still, facing the truth's first heading.
  const Eigen::Matrix3d G = rot::AxisAngleToMatrix<double>(Vec3(0, 0, 2.8));  // headings 2.8 to 3.8 rad: through pi
  Eigen::MatrixXd p = truth.people[0].root_world, o = truth.people[0].root_orient;
  for (int t = 0; t < T; ++t) {
    p.row(t) = (G * p.row(t).transpose() + Eigen::Vector3d(5, -2, 0)).transpose();
    o.row(t) = rot::MatrixToAxisAngle<double>(G * rot::AxisAngleToMatrix<double>(o.row(t).transpose())).transpose();
  }
  const Eigen::MatrixXd still_p = truth.people[0].root_world.row(0).replicate(T, 1);
  const Eigen::MatrixXd still_o = truth.people[0].root_orient.row(0).replicate(T, 1);
  WriteResult(dir + "/result.npz", still_p, still_o, p, o);
  const std::vector<TrajectoryDiagnostic> d = DiagnoseTrajectories(truth, dir + "/result.npz", "GLAMR");
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NEAR(d[0].true_speed_m_s, 1.0, 1e-3);
  EXPECT_NEAR(d[0].final_speed_m_s, 1.0, 1e-3);
  EXPECT_NEAR(d[0].init_speed_m_s, 0.0, 1e-12);
  EXPECT_NEAR(d[0].final_heading_err_deg, 0.0, 1e-9);
  EXPECT_NEAR(d[0].final_root_err_mm, 0.0, 1e-6);
  EXPECT_TRUE(std::isnan(d[0].true_occluded_speed_m_s));  // no visibility given: never unseen
  // Unseen from frame 30 to 59: the speeds over those steps alone.
  SequenceTruth occluded = truth;
  occluded.visible.assign(1, std::vector<bool>(T, true));
  for (int t = 30; t < 60; ++t) occluded.visible[0][t] = false;
  const TrajectoryDiagnostic o30 = DiagnoseTrajectories(occluded, dir + "/result.npz", "GLAMR").at(0);
  EXPECT_NEAR(o30.true_occluded_speed_m_s, 1.0, 1e-3);
  EXPECT_NEAR(o30.final_occluded_speed_m_s, 1.0, 1e-3);
  EXPECT_NEAR(o30.init_occluded_speed_m_s, 0.0, 1e-12);
  const MetricTable both = DiagnosticTable({d[0], o30});
  EXPECT_NEAR(both.rows[0].values[both.ColumnIndex("true_occluded_speed")], 1.0, 1e-3);  // the person who has it
  // Standing still facing the first heading: the heading error is the mean of the truth's turn,
  // (1/3 rad/s) t, over the 3 s, in degrees.
  double turn = 0, dist = 0;
  for (int t = 0; t < T; ++t) {
    turn += (1.0 / 3.0) * t / 30.0;
    dist += (truth.people[0].root_world.row(t) - truth.people[0].root_world.row(0)).norm();
  }
  EXPECT_NEAR(d[0].init_heading_err_deg, turn / T * 180 / M_PI, 1e-6);
  EXPECT_NEAR(d[0].init_root_err_mm, 1000 * dist / T, 1e-6);
  // One row per sequence and method, and the overall row.
  const MetricTable table = DiagnosticTable(d);
  ASSERT_EQ(table.rows.size(), 2u);
  EXPECT_EQ(table.rows[1].sequence, "overall");
  EXPECT_NEAR(table.rows[0].values[table.ColumnIndex("init_speed_ratio")], 0.0, 1e-9);
  EXPECT_FALSE(table.columns[table.ColumnIndex("true_speed")].ranked);  // a speed is not better for being higher
  EXPECT_TRUE(table.columns[table.ColumnIndex("final_root_err")].ranked);
  // A heading that wraps through +-pi is unwrapped, not counted as a jump of 2 pi.
  const std::vector<double> h = UnwrappedHeadings(o);
  for (int t = 1; t < T; ++t) EXPECT_LT(std::abs(h[t] - h[t - 1]), 0.1) << t;
  // A result without the initial trajectory is named.
  NpzMap bad;
  bad["root_world"] = NdArray::FromMatrix<double>(p);
  WriteNpz(dir + "/bad.npz", bad);
  try {
    DiagnoseTrajectories(truth, dir + "/bad.npz", "GLAMR");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("init_root_world"), std::string::npos) << e.what();
  }
}

// The final root error split by where the frames are: seen, in a gap between seen frames, or in
// an unseen end. Seen 0-29 and 60-79, a gap 30-59, an end 80-89; the result is the truth but for
// 0.2 m off on frames 40-49 (in the gap) and 0.5 m off on 80-89.
TEST(PipelineDiag, RootErrorOfSeenFramesGapsAndEnds) {
  const int T = 90;
  SequenceTruth truth = Truth(T);
  truth.visible.assign(1, std::vector<bool>(T, true));
  for (int t = 30; t < 60; ++t) truth.visible[0][t] = false;
  for (int t = 80; t < T; ++t) truth.visible[0][t] = false;
  Eigen::MatrixXd p = truth.people[0].root_world;
  const Eigen::MatrixXd& o = truth.people[0].root_orient;
  for (int t = 40; t < 50; ++t) p(t, 0) += 0.2;
  for (int t = 80; t < T; ++t) p(t, 1) -= 0.5;
  const std::string dir = test::TempDir("diag_parts");
  WriteResult(dir + "/result.npz", p, o, p, o);
  const TrajectoryDiagnostic d = DiagnoseTrajectories(truth, dir + "/result.npz", "GLAMR").at(0);
  EXPECT_NEAR(d.final_root_err_seen_mm, 0.0, 1e-6);
  EXPECT_NEAR(d.final_root_err_gap_mm, 10 * 200.0 / 30, 1e-6);
  EXPECT_NEAR(d.final_root_err_end_mm, 500.0, 1e-6);
  EXPECT_NEAR(d.final_root_err_mm, (10 * 200.0 + 10 * 500.0) / T, 1e-6);
  // The columns of the table, ranked; without visibility every frame is a seen one.
  const MetricTable table = DiagnosticTable({d});
  EXPECT_NEAR(table.rows[0].values[table.ColumnIndex("final_root_err_end")], 500.0, 1e-6);
  EXPECT_TRUE(table.columns[table.ColumnIndex("final_root_err_gap")].ranked);
  truth.visible.clear();
  const TrajectoryDiagnostic all = DiagnoseTrajectories(truth, dir + "/result.npz", "GLAMR").at(0);
  EXPECT_NEAR(all.final_root_err_seen_mm, all.final_root_err_mm, 1e-9);
  EXPECT_TRUE(std::isnan(all.final_root_err_gap_mm));
  EXPECT_TRUE(std::isnan(all.final_root_err_end_mm));
  // A sequence that starts unseen: those frames are an end too.
  truth.visible.assign(1, std::vector<bool>(T, true));
  for (int t = 0; t < 5; ++t) truth.visible[0][t] = false;
  const TrajectoryDiagnostic lead = DiagnoseTrajectories(truth, dir + "/result.npz", "GLAMR").at(0);
  EXPECT_NEAR(lead.final_root_err_end_mm, 0.0, 1e-6);  // frames 0-4 are exact
  EXPECT_NEAR(lead.final_root_err_seen_mm, (10 * 200.0 + 10 * 500.0) / (T - 5), 1e-6);
  // Visibility of another length than the result is an error naming the sequence.
  truth.visible[0].resize(T - 1);
  try {
    DiagnoseTrajectories(truth, dir + "/result.npz", "GLAMR");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("seq_0000"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("visibility"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace glamr::eval
