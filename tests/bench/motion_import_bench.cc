// Frames imported per second for a whole mocap folder (default ../shared/mocap): reading,
// retargeting and writing the library, per source and in total.
//   motion_import_bench [MOCAP_DIR] [OUT_DIR]
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>

#include "src/motion/import.h"

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  const std::string src = argc > 1 ? argv[1] : std::string(GLAMR_SHARED_DIR) + "/mocap";
  const std::string out = argc > 2 ? argv[2] : (fs::temp_directory_path() / "glamr-motion-import-bench").string();
  if (!fs::exists(src)) {
    std::printf("motion_import_bench: %s is absent, nothing to measure\n", src.c_str());
    return 0;
  }
  try {
    glamr::ImportOptions o;
    o.sources = {src};
    o.out_dir = out;
    const auto t0 = std::chrono::steady_clock::now();
    const glamr::ImportSummary s = glamr::ImportMotionLibrary(o);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    glamr::PrintImportSummary(s);
    int64_t frames = 0;
    for (const auto& c : s.clips) frames += c.frames;
    std::printf("motion_import_bench: %zu files, %lld output frames (30 fps) in %.1f s: %.0f frames/s (library in %s)\n",
                s.clips.size(), static_cast<long long>(frames), secs, frames / secs, out.c_str());
    return s.failures() > 0 ? 1 : 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "motion_import_bench: %s\n", e.what());
    return 1;
  }
}
