#include "src/motion/asf_amc.h"

#include <cmath>
#include <filesystem>
#include <map>

#include "src/core/fs.h"
#include "src/core/rotation.h"
#include "src/motion/text_scan.h"

namespace glamr {
namespace {

constexpr double kPi = 3.14159265358979323846;

enum Dof { kRx, kRy, kRz, kTx, kTy, kTz, kLen };

int DofIndex(std::string_view t) {
  static const char* kNames[] = {"rx", "ry", "rz", "tx", "ty", "tz", "l"};
  for (int k = 0; k < 7; ++k) {
    std::string_view n = kNames[k];
    if (t.size() == n.size()) {
      bool eq = true;
      for (size_t i = 0; i < t.size(); ++i) eq &= std::tolower(static_cast<unsigned char>(t[i])) == n[i];
      if (eq) return k;
    }
  }
  return -1;
}

// Rotation of angles (radians) about x, y, z applied in `order` ("XYZ": x first).
Quat EulerApplied(const Vec3& a, const std::string& order) {
  Quat q(1, 0, 0, 0);
  for (char c : order) {
    const int k = std::toupper(static_cast<unsigned char>(c)) - 'X';
    Quat r(std::cos(0.5 * a[k]), 0, 0, 0);
    r[1 + k] = std::sin(0.5 * a[k]);
    q = rot::QuatMul<double>(r, q);
  }
  return q;
}

bool ValidOrder(std::string_view o) {
  if (o.size() != 3) return false;
  std::string u;
  for (char c : o) u += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return u.find('X') != std::string::npos && u.find('Y') != std::string::npos && u.find('Z') != std::string::npos;
}

struct Bone {
  std::string name;
  Vec3 direction = Vec3::Zero();
  double length = 0;
  Vec3 axis = Vec3::Zero();
  std::string axis_order = "XYZ";
  std::vector<int> dofs;
  std::string parent;
  int line = 0;
};

struct Asf {
  double length_scale = 1.0;  // ':units length' (file units per inch for CMU-style files)
  bool degrees = true;
  std::vector<int> root_order;  // dof kinds in AMC order
  std::string root_axis_order = "XYZ";
  Vec3 root_position = Vec3::Zero(), root_orientation = Vec3::Zero();
  std::vector<Bone> bones;
  std::map<std::string, int> index;
};

bool StartsWithColon(std::string_view t) { return !t.empty() && t[0] == ':'; }

Asf ParseAsf(const std::string& text, const std::string& where) {
  TextScan s(text, where);
  Asf a;
  bool have_bonedata = false, have_hierarchy = false;
  std::string_view tok = s.Token();
  auto skip_comment = [&](std::string_view& t) {
    while (!t.empty() && t[0] == '#') {
      s.NextLine();
      t = s.Token();
    }
  };
  skip_comment(tok);
  while (!tok.empty()) {
    if (!StartsWithColon(tok)) throw MakeError(s.At(), ": expected a ':section' keyword, found '", tok, "'");
    const std::string section(tok);
    if (section == ":version" || section == ":name") {
      s.NextLine();
      tok = s.Token();
    } else if (section == ":units") {
      for (tok = s.Token(); !tok.empty() && !StartsWithColon(tok); tok = s.Token()) {
        if (tok[0] == '#') {
          s.NextLine();
          continue;
        }
        const std::string key(tok);
        const std::string_view val = s.TokenOnLine();
        if (key == "length") {
          a.length_scale = s.Number(val, "the length unit");
          if (!(a.length_scale >= 1e-6 && a.length_scale <= 1e6))
            throw MakeError(s.At(), ": length unit ", ShortNumber(a.length_scale), " is outside [1e-06, 1e+06]");
        } else if (key == "angle") {
          if (val == "deg" || val == "degrees") a.degrees = true;
          else if (val == "rad" || val == "radians") a.degrees = false;
          else throw MakeError(s.At(), ": angle unit '", val, "' (expected deg or rad)");
        }
        s.NextLine();
      }
    } else if (section == ":documentation") {
      // Free text (possibly Latin-1) up to the next section keyword at the start of a line.
      s.NextLine();
      for (tok = s.Token(); !tok.empty() && !StartsWithColon(tok); tok = s.Token()) s.NextLine();
    } else if (section == ":root") {
      for (tok = s.Token(); !tok.empty() && !StartsWithColon(tok); tok = s.Token()) {
        const std::string key(tok);
        if (key[0] == '#') {
          s.NextLine();
          continue;
        }
        if (key == "order") {
          for (std::string_view d = s.TokenOnLine(); !d.empty(); d = s.TokenOnLine()) {
            const int k = DofIndex(d);
            if (k < 0 || k == kLen) throw MakeError(s.At(), ": unknown root order entry '", d, "'");
            a.root_order.push_back(k);
          }
        } else if (key == "axis") {
          const std::string_view o = s.TokenOnLine();
          if (!ValidOrder(o)) throw MakeError(s.At(), ": root axis order '", o, "' is not a permutation of XYZ");
          a.root_axis_order = std::string(o);
        } else if (key == "position" || key == "orientation") {
          Vec3 v;
          for (int k = 0; k < 3; ++k) v[k] = s.Number(s.TokenOnLine(), ("a root " + key + " value").c_str());
          (key == "position" ? a.root_position : a.root_orientation) = v;
        } else {
          throw MakeError(s.At(), ": unknown root field '", key, "'");
        }
        s.NextLine();
      }
      if (a.root_order.empty()) throw MakeError(where, ": the :root section has no 'order' line");
    } else if (section == ":bonedata") {
      have_bonedata = true;
      for (tok = s.Token(); tok == "begin"; tok = s.Token()) {
        Bone b;
        b.line = s.line();
        bool have_dir = false, have_len = false;
        for (tok = s.Token(); tok != "end"; tok = s.Token()) {
          if (tok.empty()) throw MakeError(s.At(), ": truncated: bone block started on line ", b.line, " has no 'end'");
          const std::string key(tok);
          if (key == "id") {
            s.TokenOnLine();
          } else if (key == "name") {
            b.name = std::string(s.TokenOnLine());
          } else if (key == "direction") {
            for (int k = 0; k < 3; ++k) b.direction[k] = s.Number(s.TokenOnLine(), "a direction value");
            have_dir = true;
          } else if (key == "length") {
            b.length = s.Number(s.TokenOnLine(), "the bone length");
            have_len = true;
          } else if (key == "axis") {
            for (int k = 0; k < 3; ++k) b.axis[k] = s.Number(s.TokenOnLine(), "an axis angle");
            const std::string_view o = s.TokenOnLine();
            if (!ValidOrder(o)) throw MakeError(s.At(), ": bone '", b.name, "': axis order '", o, "' is not a permutation of XYZ");
            b.axis_order = std::string(o);
          } else if (key == "dof") {
            for (std::string_view d = s.TokenOnLine(); !d.empty(); d = s.TokenOnLine()) {
              const int k = DofIndex(d);
              if (k < 0) throw MakeError(s.At(), ": bone '", b.name, "': unknown dof '", d, "'");
              b.dofs.push_back(k);
            }
          } else if (key == "limits") {
            // One "(lo hi)" pair per dof, possibly over several lines.
            size_t closed = 0;
            while (closed < std::max<size_t>(1, b.dofs.size())) {
              const std::string_view t = s.Token();
              if (t.empty()) throw MakeError(s.At(), ": truncated limits of bone '", b.name, "'");
              closed += t.find(')') != std::string_view::npos;
            }
          } else if (key == "bodymass" || key == "cofmass") {
            s.TokenOnLine();
          } else if (key[0] == '#') {
          } else {
            throw MakeError(s.At(), ": bone '", b.name, "': unknown field '", key, "'");
          }
          s.NextLine();
        }
        if (b.name.empty()) throw MakeError(where, ":", b.line, ": bone without a name");
        if (!have_dir || !have_len) throw MakeError(where, ":", b.line, ": bone '", b.name, "' lacks its direction or length");
        if (a.index.count(b.name) || b.name == "root") throw MakeError(where, ":", b.line, ": bone name '", b.name, "' appears twice");
        a.index[b.name] = static_cast<int>(a.bones.size());
        a.bones.push_back(b);
      }
    } else if (section == ":hierarchy") {
      have_hierarchy = true;
      tok = s.Token();
      if (tok != "begin") throw MakeError(s.At(), ": expected 'begin' after :hierarchy");
      s.NextLine();
      for (tok = s.Token(); tok != "end"; tok = s.Token()) {
        if (tok.empty()) throw MakeError(s.At(), ": truncated: :hierarchy has no 'end'");
        const std::string parent(tok);
        if (parent != "root" && !a.index.count(parent)) throw MakeError(s.At(), ": hierarchy names unknown bone '", parent, "'");
        for (std::string_view c = s.TokenOnLine(); !c.empty(); c = s.TokenOnLine()) {
          auto it = a.index.find(std::string(c));
          if (it == a.index.end()) throw MakeError(s.At(), ": hierarchy names unknown bone '", c, "'");
          if (!a.bones[it->second].parent.empty()) throw MakeError(s.At(), ": bone '", c, "' has two parents");
          a.bones[it->second].parent = parent;
        }
        s.NextLine();
      }
      tok = s.Token();
    } else {
      // Unknown sections (e.g. :skin) are skipped up to the next one.
      s.NextLine();
      for (tok = s.Token(); !tok.empty() && !StartsWithColon(tok); tok = s.Token()) s.NextLine();
    }
    skip_comment(tok);
  }
  if (!have_bonedata || !have_hierarchy) throw MakeError(where, ": not a complete ASF skeleton (missing :bonedata or :hierarchy)");
  for (const Bone& b : a.bones)
    if (b.parent.empty()) throw MakeError(where, ":", b.line, ": bone '", b.name, "' is not in the :hierarchy");
  return a;
}

}  // namespace

SourceMotion ReadAsfAmc(const std::string& asf_path, const std::string& amc_path, const AsfOptions& options) {
  if (!std::filesystem::exists(asf_path))
    throw MakeError(amc_path, ": its ASF skeleton ", asf_path, " is missing");
  const Asf a = ParseAsf(ReadMaybeGzipped(asf_path), asf_path);
  const double ang = a.degrees ? kPi / 180 : 1.0;

  SourceMotion m;
  m.file = amc_path;
  m.format = "asf/amc";
  m.fps = options.fps;
  // CMU-style units: lengths are inches times the length scale.
  m.metres_per_unit = 0.0254 / a.length_scale;
  // Joint order: root, then bones in parent-first order, End Sites after their bone.
  std::map<std::string, int> joint_of;  // bone name -> joint index
  m.joints.push_back({"root", -1, Vec3::Zero(), false});
  joint_of["root"] = 0;
  std::vector<int> joint_bone{-1};  // joint -> bone index (-1 root or end site)
  std::vector<bool> placed(a.bones.size(), false);
  for (bool progress = true; progress;) {
    progress = false;
    for (size_t b = 0; b < a.bones.size(); ++b) {
      if (placed[b] || !joint_of.count(a.bones[b].parent)) continue;
      const int pj = joint_of[a.bones[b].parent];
      const int pb = joint_bone[pj];
      SourceJoint j;
      j.name = a.bones[b].name;
      j.parent = pj;
      j.offset = pb < 0 ? Vec3::Zero() : Vec3(a.bones[pb].direction.normalized() * a.bones[pb].length);
      joint_of[j.name] = static_cast<int>(m.joints.size());
      m.joints.push_back(j);
      joint_bone.push_back(static_cast<int>(b));
      placed[b] = progress = true;
    }
  }
  for (size_t b = 0; b < a.bones.size(); ++b)
    if (!placed[b]) throw MakeError(asf_path, ":", a.bones[b].line, ": bone '", a.bones[b].name, "' is not connected to the root");
  const int bone_joints = static_cast<int>(m.joints.size());
  for (int j = 1; j < bone_joints; ++j) {
    bool has_child = false;
    for (int k = 1; k < bone_joints; ++k) has_child |= m.joints[k].parent == j;
    if (has_child) continue;
    const Bone& b = a.bones[joint_bone[j]];
    m.joints.push_back({b.name + "_end", j, b.direction.normalized() * b.length, true});
    joint_bone.push_back(-1);
  }
  const int J = m.num_joints();
  // Per joint: C and C^-1 of its axis.
  std::vector<Quat> C(J, Quat(1, 0, 0, 0));
  C[0] = EulerApplied(a.root_orientation * ang, a.root_axis_order);
  for (int j = 1; j < J; ++j)
    if (joint_bone[j] >= 0) C[j] = EulerApplied(a.bones[joint_bone[j]].axis * ang, a.bones[joint_bone[j]].axis_order);

  // AMC frames.
  const std::string text = ReadMaybeGzipped(amc_path);
  TextScan s(text, amc_path);
  double amc_ang = ang;
  std::vector<std::vector<double>> rows;  // per frame, per joint values in dof order (flattened)
  std::vector<Quat> q_frame;
  std::vector<std::vector<double>> quats, trans;
  std::vector<int> seen(J, -1);
  std::string_view tok = s.Token();
  while (!tok.empty() && (tok[0] == '#' || tok[0] == ':')) {
    if (tok == ":DEGREES") amc_ang = kPi / 180;
    if (tok == ":RADIANS") amc_ang = 1.0;
    s.NextLine();
    tok = s.Token();
  }
  std::vector<double> fq, ft;
  int frame = 0;
  auto finish_frame = [&](int line) {
    for (int j = 0; j < bone_joints; ++j) {
      const bool needs = j == 0 || !a.bones[joint_bone[j]].dofs.empty();
      if (needs && seen[j] != frame)
        throw MakeError(amc_path, ":", line, ": frame ", frame, " has no values for bone '", m.joints[j].name, "'",
                        line == s.line() && s.AtEnd() ? " (truncated file?)" : "");
    }
    quats.push_back(fq);
    trans.push_back(ft);
  };
  int frame_line = 0;
  while (!tok.empty()) {
    const double n = s.Number(tok, "a frame number");
    if (n != frame + 1) throw MakeError(s.At(), ": frame number ", tok, " out of sequence (expected ", frame + 1, ")");
    ++frame;
    frame_line = s.line();
    s.NextLine();
    fq.assign(4 * J, 0.0);
    ft.assign(3 * J, 0.0);
    for (int j = 0; j < J; ++j) {
      fq[4 * j] = 1;
      for (int k = 0; k < 3; ++k) ft[3 * j + k] = m.joints[j].offset[k];
    }
    for (int k = 0; k < 3; ++k) ft[k] = a.root_position[k];
    for (tok = s.Token(); !tok.empty(); tok = s.Token()) {
      const char c0 = tok[0];
      if ((c0 >= '0' && c0 <= '9') || c0 == '-' || c0 == '+') break;  // next frame number
      if (c0 == '#') {
        s.NextLine();
        continue;
      }
      auto it = joint_of.find(std::string(tok));
      if (it == joint_of.end()) throw MakeError(s.At(), ": unknown bone '", tok, "' (not in ", asf_path, ")");
      const int j = it->second;
      if (seen[j] == frame) throw MakeError(s.At(), ": bone '", tok, "' appears twice in frame ", frame);
      seen[j] = frame;
      const std::vector<int>& dofs = j == 0 ? a.root_order : a.bones[joint_bone[j]].dofs;
      Vec3 angles = Vec3::Zero();
      std::string order;
      for (int d : dofs) {
        const std::string_view v = s.TokenOnLine();
        if (v.empty())
          throw MakeError(s.At(), ": bone '", m.joints[j].name, "' has fewer values than its ", dofs.size(), " dof");
        const double x = s.Number(v, "a dof value");
        if (d <= kRz) {
          angles[d] = x * amc_ang;
          order += static_cast<char>('X' + d);
        } else if (d <= kTz) {
          ft[3 * j + (d - kTx)] = x;
        }
      }
      if (!s.LineDone()) throw MakeError(s.At(), ": bone '", m.joints[j].name, "' has more values than its ", dofs.size(), " dof");
      const Quat M = EulerApplied(angles, order);
      const Quat L = rot::QuatMul<double>(rot::QuatMul<double>(C[j], M), rot::QuatConj<double>(C[j]));
      for (int k = 0; k < 4; ++k) fq[4 * j + k] = L[k];
      s.NextLine();
    }
    finish_frame(frame_line);
  }
  if (frame == 0) throw MakeError(amc_path, ": no frames");
  const int T = frame;
  m.local_quat.resize(T, 4 * J);
  m.local_trans.resize(T, 3 * J);
  for (int t = 0; t < T; ++t) {
    m.local_quat.row(t) = Eigen::Map<const Eigen::RowVectorXd>(quats[t].data(), 4 * J);
    m.local_trans.row(t) = Eigen::Map<const Eigen::RowVectorXd>(trans[t].data(), 3 * J);
  }
  return m;
}

}  // namespace glamr
