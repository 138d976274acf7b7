// A filmstrip for checking a retargeted clip by eye: N frames side by side, each showing the
// source skeleton (grey) next to the retargeted SMPL joints (colour: left blue, right red),
// seen from the side of the walking direction.
#pragma once

#include <string>

#include "src/motion/retarget.h"

namespace glamr {

struct PreviewOptions {
  int frames = 8;         // panels
  int panel_px = 240;     // panel height and width
};

// Writes a PNG (atomically). `r` comes from Retarget (source_world and smpl_joints filled);
// `source` gives the source skeleton's parents. Throws when the clip is empty.
void WritePreviewStrip(const RetargetResult& r, const SourceMotion& source, const std::string& png_path,
                       const PreviewOptions& options = {});

}  // namespace glamr
