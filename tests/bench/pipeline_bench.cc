// Seconds for the GLAMR pipeline on a 300-frame one-person sequence (target: under 10 s on 2
// cores), with the trained networks when models/infiller.pt and models/trajpred_pipeline.pt exist and
// with untrained ones of the default sizes otherwise (the output says which), then Stage IV
// alone on exact estimates (a perturbed start; the root error is the largest distance of the
// result's pelvis from the truth), with the default weights and with the camera-rotation
// smoothness off (the truth is then the exact optimum).
//
// With a motion library (`glamr motion import`), the whole pipeline again with motion matching
// in Stages II and III (scenes/glamr-run-matched.yaml: infill_match and trajectory_match on its
// train split), the database build timed apart (once per process).
//
//   build/bench/pipeline_bench [frames=300] [threads=1] [stage IV max iterations=30] [library]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "src/body/default_body.h"
#include "src/glamr/global_opt.h"
#include "src/glamr/observations.h"
#include "src/glamr/pipeline.h"
#include "src/motion/library.h"
#include "src/motion/motion_match.h"
#include "src/nn/infiller.h"
#include "src/nn/trajpred.h"
#include "tests/glamr/scene_fixture.h"

int main(int argc, char** argv) {
  using namespace glamr;
  using Clock = std::chrono::steady_clock;
  const int frames = argc > 1 ? std::atoi(argv[1]) : 300;
  const int threads = argc > 2 ? std::atoi(argv[2]) : 1;
  const int max_iterations = argc > 3 ? std::atoi(argv[3]) : GlobalOptOptions{}.max_iterations;
  test::SceneOptions so;
  so.frames = frames;
  const test::Scene scene = test::MakeScene(so);
  DefaultBodyModel();  // built once per process; not part of the timing

  const std::string root = GLAMR_SOURCE_DIR;
  const std::string infiller_path = root + "/models/infiller.pt", trajpred_path = root + "/models/trajpred_pipeline.pt";
  const bool trained = std::filesystem::exists(infiller_path) && std::filesystem::exists(trajpred_path);
  {
    const std::string dir = (std::filesystem::temp_directory_path() / "glamr-pipeline-bench").string();
    std::vector<std::vector<bool>> vis(1, std::vector<bool>(frames, true));
    for (int t = frames / 3; t < frames / 3 + 60 && t < frames; ++t) vis[0][t] = false;  // a 2 s occlusion
    test::WriteObsNpz(scene, dir + "/obs.npz", vis);
    const auto t0 = Clock::now();
    const Observations obs = LoadObservations(dir + "/obs.npz");
    // Without checkpoints, networks of the default sizes with random weights: the same cost,
    // a meaningless prediction.
    const nn::Infiller infiller = trained ? nn::Infiller::Load(infiller_path) : nn::Infiller(nn::InfillerConfig{}, 1);
    const nn::TrajPredictor predictor = trained ? nn::TrajPredictor::Load(trajpred_path) : nn::TrajPredictor(nn::TrajPredConfig{}, 2);
    const double load_s = std::chrono::duration<double>(Clock::now() - t0).count();
    PipelineConfig config;
    config.stage4.num_threads = threads;
    const PipelineResult r = RunPipeline(DefaultBodyModel(), obs, infiller, predictor, config);
    const double total = std::chrono::duration<double>(Clock::now() - t0).count();
    std::printf("whole pipeline (%s networks), %d frames, 1 person, 60 occluded, %d Ceres thread(s): %.3f s\n",
                trained ? "trained" : "UNTRAINED default-size", frames, threads, total);
    std::printf("  load %.3f s\n", load_s);
    for (const auto& [name, s] : r.timings_s) std::printf("  %s %.3f s\n", name.c_str(), s);
    std::printf("  stage IV iterations %d\n", r.stage4_iterations);
    if (argc > 4) {
      auto tb = Clock::now();
      const MotionMatchDatabase db = MotionMatchDatabase::Build(LoadLibrarySplit(argv[4], "train"));
      std::printf("motion-matching database of %s (train split, %d frames): %.3f s\n", argv[4], db.num_frames(),
                  std::chrono::duration<double>(Clock::now() - tb).count());
      PipelineConfig mc = LoadPipelineConfig(root + "/scenes/glamr-run-matched.yaml");
      mc.match_motions = mc.traj_match_motions = argv[4];
      mc.stage4.num_threads = threads;
      tb = Clock::now();
      const PipelineResult rm = RunPipeline(DefaultBodyModel(), obs, infiller, predictor, mc, nullptr, &db, &db);
      std::printf("whole pipeline with motion matching in Stages II and III (occluded_weight %.2f): %.3f s\n",
                  mc.traj_match_occluded_weight, std::chrono::duration<double>(Clock::now() - tb).count());
      for (const auto& [name, s] : rm.timings_s) std::printf("  %s %.3f s\n", name.c_str(), s);
    }
  }
  // Stage IV alone on exact estimates and an exact ego prediction.
  const GlobalOptInput in = test::MakeOptInput(scene);
  GlobalOptInput at_truth = in;  // the energy of the truth itself, for comparison with the optimum found
  at_truth.people[0].init_root_world = scene.truth[0].trans;
  at_truth.people[0].init_orient_world = scene.truth[0].root_orient;
  at_truth.init_cam_from_world = scene.cam_from_world;
  GlobalOptOptions one;
  one.max_iterations = 1;
  const double truth_cost = OptimizeGlobal(DefaultBodyModel(), at_truth, one).initial_cost;
  one.weights.cam_rot_smooth = 0;
  const double truth_cost_no_rot = OptimizeGlobal(DefaultBodyModel(), at_truth, one).initial_cost;
  one.weights.cam_rot_accel = 1e1;
  const double truth_cost_accel = OptimizeGlobal(DefaultBodyModel(), at_truth, one).initial_cost;
  // The last run switches off the camera-rotation smoothness, the one prior that the truth
  // does not satisfy here (the camera pans to follow the walker): the optimum is then the truth.
  // Run 3 replaces it by the angular-acceleration prior (cam_rot_accel), which a steady pan
  // does not pay.
  for (int run = 0; run < 4; ++run) {
    const char* solver = run == 1 ? "sparse_schur" : "sparse_normal_cholesky";
    GlobalOptOptions o;
    o.num_threads = threads;
    o.linear_solver = solver;
    o.max_iterations = max_iterations;
    if (run >= 2) o.weights.cam_rot_smooth = 0;
    if (run == 3) o.weights.cam_rot_accel = 1e1;
    const auto t0 = Clock::now();
    const GlobalOptResult r = OptimizeGlobal(DefaultBodyModel(), in, o);
    const double s = std::chrono::duration<double>(Clock::now() - t0).count();
    std::printf("stage IV, %d frames, 1 person, %s%s, %d thread(s): %.3f s, %d iterations, root error %.3f m, cost %.6g -> %.6g "
                "(the truth's %.6g)\n",
                frames, solver,
                run == 2   ? ", camera rotation smoothness 0"
                : run == 3 ? ", camera rotation smoothness 0, angular acceleration 1e1"
                           : "",
                threads, s, r.iterations, test::MaxRootError(r.root_world[0], scene.truth[0].trans), r.initial_cost, r.final_cost,
                run == 2 ? truth_cost_no_rot : run == 3 ? truth_cost_accel : truth_cost);
  }
  return 0;
}
