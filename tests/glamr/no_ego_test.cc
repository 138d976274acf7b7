// The ablation "w/o Opt Ego Trajectory" (GlobalOptOptions::world_trajectory_reg): Stage IV
// regularises the world root trajectory itself towards Stage III's.
#include <gtest/gtest.h>

#include <algorithm>

#include "src/glamr/observations.h"
#include "src/glamr/pipeline.h"
#include "src/nn/infiller.h"
#include "src/nn/trajpred.h"
#include "tests/glamr/scene_fixture.h"
#include "tests/test_util.h"

namespace glamr {
namespace {

double MaxRowDistance(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  double worst = 0;
  for (int t = 0; t < a.rows(); ++t) worst = std::max(worst, (a.row(t) - b.row(t)).norm());
  return worst;
}

struct NoEgoCase {
  test::Scene scene;
  Observations obs;
  nn::Infiller infiller{nn::InfillerConfig{}, 3};
  nn::TrajPredictor predictor{nn::TrajPredConfig{}, 4};  // untrained: far from the estimates
};

NoEgoCase MakeCase(const std::string& name) {
  NoEgoCase c;
  test::SceneOptions so;
  so.frames = 60;
  c.scene = test::MakeScene(so);
  const std::string dir = test::TempDir(name);
  std::vector<std::vector<bool>> vis(1, std::vector<bool>(c.scene.T, true));
  for (int t = 20; t < 40; ++t) vis[0][t] = false;
  test::WriteObsNpz(c.scene, dir + "/obs.npz", vis);
  c.obs = LoadObservations(dir + "/obs.npz");
  return c;
}

TEST(NoEgo, RunsAndDiffersFromGlamr) {
  const NoEgoCase c = MakeCase("no-ego");
  PipelineConfig glamr;
  glamr.stage4.max_iterations = 20;
  glamr.static_camera_candidate = false;  // the free-camera run, from the same start as the ablation's
  PipelineConfig no_ego = glamr;
  no_ego.stage4.world_trajectory_reg = true;
  const PipelineResult g = RunPipeline(DefaultBodyModel(), c.obs, c.infiller, c.predictor, glamr);
  const PipelineResult n = RunPipeline(DefaultBodyModel(), c.obs, c.infiller, c.predictor, no_ego);
  ASSERT_EQ(n.people.size(), 1u);
  EXPECT_TRUE(n.people[0].root_world.allFinite());
  EXPECT_TRUE(n.people[0].root_orient.allFinite());
  EXPECT_LE(n.stage4_final_cost, n.stage4_initial_cost);
  // Same inputs and initialisation, another energy: another optimum.
  EXPECT_LT(MaxRowDistance(g.people[0].init_root_world, n.people[0].init_root_world), 1e-12);
  EXPECT_GT(MaxRowDistance(g.people[0].root_world, n.people[0].root_world), 0.01);
  EXPECT_NE(g.stage4_final_cost, n.stage4_final_cost);
  // Where the person is seen, both still fit the camera-frame estimates.
  for (const PipelineResult* r : {&g, &n}) {
    const Eigen::Matrix4d& C = r->cam_from_world[5];
    const Eigen::Vector3d pc = C.topLeftCorner<3, 3>() * r->people[0].root_world.row(5).transpose() + C.topRightCorner<3, 1>();
    EXPECT_LT((pc - c.scene.est_root_cam[0].row(5).transpose()).norm(), 0.3);
  }
}

// With a dominant weight the world trajectory stays on Stage III's (the initial trajectory);
// the ego regulariser, which leaves the path free to move as a whole, does not hold it there.
TEST(NoEgo, AStrongWeightHoldsTheWorldTrajectory) {
  const NoEgoCase c = MakeCase("no-ego-strong");
  PipelineConfig no_ego;
  no_ego.stage4.max_iterations = 30;
  no_ego.stage4.world_trajectory_reg = true;
  no_ego.stage4.weights.reg_world_pos = no_ego.stage4.weights.reg_world_orient = 1e9;
  const PipelineResult n = RunPipeline(DefaultBodyModel(), c.obs, c.infiller, c.predictor, no_ego);
  EXPECT_LT(MaxRowDistance(n.people[0].root_world, n.people[0].init_root_world), 0.01);
  PipelineConfig glamr;
  glamr.stage4.max_iterations = 30;
  const PipelineResult g = RunPipeline(DefaultBodyModel(), c.obs, c.infiller, c.predictor, glamr);
  EXPECT_GT(MaxRowDistance(g.people[0].root_world, g.people[0].init_root_world), 0.05);
}

}  // namespace
}  // namespace glamr
