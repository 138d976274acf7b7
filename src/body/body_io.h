// Reading and writing body models in the SMPL .npz layout, and meshes as OBJ.
#pragma once

#include <string>

#include "src/body/body_model.h"

namespace glamr {

// Loads an SMPL-layout .npz (v_template, shapedirs, posedirs, J_regressor, weights,
// kintree_table, f); other members are ignored. Throws naming the file and the field that is
// missing or of the wrong shape.
BodyModel LoadBodyModelNpz(const std::string& path);
// Writes the model in the same layout (float64 arrays, int32 faces and tree) atomically.
void SaveBodyModelNpz(const BodyModel& model, const std::string& path);

// "default" gives DefaultBodyModel(); anything else is a path to an SMPL-layout .npz.
const BodyModel& BodyModelByName(const std::string& name_or_path);

// Writes vertices and faces as a Wavefront OBJ (atomically).
void WriteObj(const std::string& path, const RowMatX3d& vertices, const RowMatX3i& faces);

}  // namespace glamr
