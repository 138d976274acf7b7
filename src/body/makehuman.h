// Conversion of the CC0 MakeHuman hm08 base mesh, its game_engine rig and weights, and its
// macro targets into the SMPL-layout BodyModel (`glamr body import-makehuman`,
// docs/body-model.md "MakeHuman body").
#pragma once

#include <string>
#include <vector>

#include "src/body/body_model.h"

namespace glamr {

struct MakeHumanImportOptions {
  int regressor_vertices = 128;  // body vertices per joint of the fitted joint regressor
  double regressor_ridge = 1e-6; // pull towards equal weights (m^2)
  bool t_pose = true;            // turn the A-pose arms to SMPL's T-pose rest
};

struct MakeHumanImportReport {
  int source_vertices = 0, body_vertices = 0, faces = 0, bones = 0;
  double height_m = 0;
  double arm_angle_deg[2] = {0, 0};        // A-pose angle of the left / right upper arm below horizontal
  double regressor_rest_error_mm = 0;      // worst |J_regressor v - rig joint| on the rest template
  double regressor_shape_error_mm = 0;     // worst over the templates shaped by each direction at +1
  int max_influences_before = 0;           // per vertex, after merging bones onto SMPL joints
  int vertices_trimmed = 0;                // had more than 4 influences: kept the 4 largest
  std::vector<std::string> shape_names;    // shape directions built
  std::vector<std::string> missing_targets;  // target files a direction needed that were absent
};

// Reads DIR/base.obj, DIR/rig.game_engine.json, DIR/weights.game_engine.json and
// DIR/targets/macrodetails/ (optional: without it the model has no shape directions). Throws
// glamr::Error naming the file and line or field at fault.
BodyModel ImportMakeHuman(const std::string& dir, const MakeHumanImportOptions& options = {},
                          MakeHumanImportReport* report = nullptr);

}  // namespace glamr
