#include "src/cli/train_data.h"

#include <algorithm>
#include <map>
#include <sstream>

#include "src/core/error.h"
#include "src/motion/library.h"
#include "src/motion/procedural.h"

namespace glamr::cli {

TrainingData LoadTrainingData(const std::string& motions, int procedural, const std::string& who) {
  if (!motions.empty() && procedural > 0) throw MakeError(who, ": give --motions DIR or --procedural N, not both");
  TrainingData d;
  std::string where;
  if (!motions.empty()) {
    d.train = LoadLibrarySplit(motions, "train");
    d.val = LoadLibrarySplit(motions, "val");
    where = "motion library " + motions + " (train split; val split for selection)";
  } else if (procedural > 0) {
    for (int i = 0; i < procedural + std::max(1, procedural / 10); ++i) {
      ProceduralMotionOptions po;
      po.seed = static_cast<uint64_t>(i);
      po.duration_s = 20;
      po.gait = "mixed";
      (i < procedural ? d.train : d.val).push_back(ProceduralMotion(po));
    }
    where = "procedural motion (src/motion/procedural.h, CC0)";
  } else {
    throw MakeError(who, ": give --motions DIR (a motion library with index.json) or --procedural N");
  }
  std::map<std::string, std::pair<int, double>> by;
  double total = 0;
  for (const MotionClip& c : d.train) {
    auto& e = by[c.licence + " " + c.skeleton];
    e.first += 1;
    e.second += c.duration_s() / 60.0;
    total += c.duration_s() / 60.0;
  }
  std::ostringstream os;
  os.precision(3);
  os << where << ": " << d.train.size() << " training clips, " << total << " min;";
  for (const auto& [k, v] : by) os << " [" << k << ": " << v.first << " clips, " << v.second << " min]";
  d.description = os.str();
  return d;
}

}  // namespace glamr::cli
