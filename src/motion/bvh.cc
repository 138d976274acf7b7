#include "src/motion/bvh.h"

#include <cmath>
#include <limits>
#include <unordered_set>

#include "src/core/fs.h"
#include "src/core/rotation.h"
#include "src/core/validate.h"
#include "src/motion/text_scan.h"

namespace glamr {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
// Joints a skeleton may have (End Sites included): mocap skeletons have tens to a few hundred;
// more is a generated or corrupt file that would only cost minutes of work before failing.
constexpr int kMaxBvhJoints = 10000;

// Channel kinds: 0-2 position x/y/z, 3-5 rotation about x/y/z.
struct BvhChannels {
  std::vector<int> kind;
};

int ChannelKind(std::string_view name) {
  static const char* kNames[] = {"Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"};
  for (int k = 0; k < 6; ++k)
    if (name == kNames[k]) return k;
  return -1;
}

void Expect(TextScan& s, std::string_view want) {
  const std::string_view tok = s.Token();
  if (tok != want) throw MakeError(s.At(), ": expected '", want, "', found '", tok.empty() ? "end of file" : std::string(tok), "'");
}

Vec3 ReadVec3(TextScan& s, const char* what) {
  Vec3 v;
  for (int k = 0; k < 3; ++k) v[k] = s.Number(s.Token(), what);
  return v;
}

}  // namespace

SourceMotion ParseBvh(const std::string& text, const std::string& where) {
  TextScan s(text, where);
  SourceMotion m;
  m.file = where;
  m.format = "bvh";
  std::vector<BvhChannels> channels;
  Expect(s, "HIERARCHY");
  std::vector<int> stack;  // open joints
  std::unordered_set<std::string> names;
  std::string_view tok = s.Token();
  if (tok != "ROOT") throw MakeError(s.At(), ": expected 'ROOT', found '", tok, "'");
  bool first = true;
  while (true) {
    if (!first) tok = s.Token();
    first = false;
    if (tok == "ROOT" || tok == "JOINT" || tok == "End") {
      if (tok == "ROOT" && !stack.empty()) throw MakeError(s.At(), ": ROOT inside another joint");
      if (tok == "ROOT" && !m.joints.empty()) throw MakeError(s.At(), ": a second ROOT (only one skeleton per file is supported)");
      if (tok != "ROOT" && stack.empty()) throw MakeError(s.At(), ": '", tok, "' outside the ROOT joint");
      if (m.num_joints() >= kMaxBvhJoints)
        throw MakeError(s.At(), ": more than ", kMaxBvhJoints, " joints (End Sites included); not a mocap skeleton");
      SourceJoint j;
      j.parent = stack.empty() ? -1 : stack.back();
      if (tok == "End") {
        Expect(s, "Site");
        j.end_site = true;
        j.name = m.joints[j.parent].name + "_end";
        names.insert(j.name);
      } else {
        const std::string_view name = s.TokenOnLine();
        if (name.empty() || name == "{") throw MakeError(s.At(), ": ", tok, " without a name");
        j.name = std::string(name);
        if (!names.insert(j.name).second) throw MakeError(s.At(), ": joint name '", j.name, "' appears twice");
      }
      Expect(s, "{");
      Expect(s, "OFFSET");
      j.offset = ReadVec3(s, "an OFFSET value");
      BvhChannels ch;
      if (!j.end_site) {
        Expect(s, "CHANNELS");
        const double n = s.Number(s.TokenOnLine(), "the channel count");
        if (n != 3 && n != 6)
          throw MakeError(s.At(), ": joint '", j.name, "' has ", n, " channels; 3 (rotations) or 6 (positions and rotations) are supported");
        int rotations = 0;
        for (int c = 0; c < static_cast<int>(n); ++c) {
          const std::string_view cname = s.TokenOnLine();
          const int k = ChannelKind(cname);
          if (k < 0)
            throw MakeError(s.At(), ": joint '", j.name, "': ", cname.empty() ? "fewer channel names than the count " + std::to_string(static_cast<int>(n))
                                                                            : "unknown channel '" + std::string(cname) + "'");
          for (int prev : ch.kind)
            if (prev == k) throw MakeError(s.At(), ": joint '", j.name, "' lists channel '", cname, "' twice");
          rotations += k >= 3;
          ch.kind.push_back(k);
        }
        if (rotations != 3) throw MakeError(s.At(), ": joint '", j.name, "' has ", rotations, " rotation channels, expected 3");
        if (!s.LineDone()) throw MakeError(s.At(), ": joint '", j.name, "' lists more channel names than the count ", static_cast<int>(n));
      }
      m.joints.push_back(j);
      channels.push_back(ch);
      stack.push_back(static_cast<int>(m.joints.size()) - 1);
    } else if (tok == "}") {
      if (stack.empty()) throw MakeError(s.At(), ": unbalanced '}'");
      stack.pop_back();
      if (stack.empty()) break;
    } else {
      throw MakeError(s.At(), ": expected JOINT, End Site or '}', found '", tok.empty() ? "end of file" : std::string(tok), "'");
    }
  }
  Expect(s, "MOTION");
  Expect(s, "Frames:");
  const double frames_d = s.Number(s.TokenOnLine(), "the frame count");
  const int64_t declared = RequireWholeNumber(frames_d, 0, std::numeric_limits<int>::max(), s.At() + ": the frame count");
  const int frames_line = s.line();
  Expect(s, "Frame");
  Expect(s, "Time:");
  const double dt = s.Number(s.TokenOnLine(), "the frame time");
  // 1 fps to 100 kHz: a frame time outside is a unit mistake (Frame Time: 100 would resample to
  // hundreds of thousands of frames).
  if (!(dt > 0)) throw MakeError(s.At(), ": frame time must be positive, got ", ShortNumber(dt));
  if (dt > 1.0 || dt < 1e-5)
    throw MakeError(s.At(), ": frame time ", ShortNumber(dt), " s is outside [1e-05, 1] s (1 fps to 100 kHz; it is seconds per frame)");
  m.fps = 1.0 / dt;
  // Round rates like 1/0.0083333 to 120.
  if (std::abs(m.fps - std::round(m.fps)) < 1e-3 * m.fps) m.fps = std::round(m.fps);
  s.NextLine();

  const int J = m.num_joints();
  int values_per_frame = 0;
  for (const BvhChannels& c : channels) values_per_frame += static_cast<int>(c.kind.size());
  // Frames are counted as read, not trusted from the header: files that declare one frame
  // fewer or more than they hold exist (assimp's Boxing_Toes.bvh); the text bounds the count.
  std::vector<double> values;
  std::vector<double> v(values_per_frame);
  int T = 0;
  while (true) {
    while (!s.AtEnd() && s.LineDone()) s.NextLine();  // blank lines between frames
    if (s.AtEnd()) break;
    for (int k = 0; k < values_per_frame; ++k) {
      const std::string_view tk = s.TokenOnLine();
      if (tk.empty())
        throw MakeError(s.At(), ": frame ", T, " has ", k, " values, expected ", values_per_frame, " (the channels of ", J, " joints)");
      v[k] = s.Number(tk, "a channel value");
    }
    if (!s.LineDone()) throw MakeError(s.At(), ": frame ", T, " has more than ", values_per_frame, " values");
    s.NextLine();
    values.insert(values.end(), v.begin(), v.end());
    ++T;
  }
  if (T == 0) throw MakeError(s.At(), ": no frame data (the header declares ", declared, " frames)");
  if (T != declared) {
    const std::string w = where + ":" + std::to_string(frames_line) + ": the header declares " + std::to_string(declared) +
                          " frames, the file holds " + std::to_string(T) + (T < declared ? " (truncated?)" : "") +
                          "; reading the " + std::to_string(T) + " complete frames";
    m.warnings.push_back(w);
    Warn(w);
  }
  m.local_quat.resize(T, 4 * J);
  m.local_trans.resize(T, 3 * J);
  for (int t = 0; t < T; ++t) {
    int k = t * values_per_frame;
    for (int j = 0; j < J; ++j) {
      Vec3 tr = m.joints[j].offset;
      Quat q(1, 0, 0, 0);
      for (int kind : channels[j].kind) {
        const double x = values[k++];
        if (kind < 3) {
          tr[kind] = x;
        } else {
          const double h = 0.5 * x * kDegToRad;
          Quat r(std::cos(h), 0, 0, 0);
          r[kind - 2] = std::sin(h);
          q = rot::QuatMul<double>(q, r);
        }
      }
      m.local_quat.block<1, 4>(t, 4 * j) = q.transpose();
      m.local_trans.block<1, 3>(t, 3 * j) = tr.transpose();
    }
  }
  return m;
}

SourceMotion ReadBvh(const std::string& path) { return ParseBvh(ReadMaybeGzipped(path), path); }

}  // namespace glamr
