// The procedural default body: built by our code, in SMPL's layout, about 1.70 m tall.
#pragma once

#include <string>
#include <vector>

#include "src/body/body_model.h"

namespace glamr {

struct DefaultBodyOptions {
  double grid_step_m = 0.018;  // iso-surface sampling step; sets the vertex count (~7k)
  int smoothing_iterations = 4;
};

// The ten shape directions, in order, with what +1 does (metres are per unit beta).
const std::vector<std::string>& DefaultShapeNames();

// Builds the default body: one closed mesh extracted from a smooth implicit body around an
// anthropometric skeleton (SMPL joint order, pelvis at the origin, feet on y = -0.94), smooth
// skin weights (at most 4 influences), an exact joint regressor and ten shape directions.
BodyModel BuildDefaultBody(const DefaultBodyOptions& options = {});
// The default body with default options, made once per process by LoadOrBuildDefaultBody.
const BodyModel& DefaultBodyModel();

// BuildDefaultBody through a per-user cache: the file DefaultBodyCachePath(options) when it
// holds the body for DefaultBodyCacheKey(options), else a fresh build, then written there
// (temporary name + rename, so concurrent processes are safe). Any cache problem (unreadable,
// stale, corrupt, unwritable) falls back to building. GLAMR_CACHE=0 turns the cache off.
BodyModel LoadOrBuildDefaultBody(const DefaultBodyOptions& options = {});
// What decides the built body's bits: format revision, glamr version, a hash of the builder's
// sources, compiler, Eigen version and the options.
std::string DefaultBodyCacheKey(const DefaultBodyOptions& options);
// UserCacheDir()/default-body-<FNV-1a of the key>.npz, or "" when caching is off.
std::string DefaultBodyCachePath(const DefaultBodyOptions& options);

}  // namespace glamr
