#include "hypotrack/model/body_model.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

#include "hypotrack/model/auto_mapping.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/text_file.hpp"
#include "util/yaml_key.hpp"

namespace hypotrack {
namespace {

constexpr std::array<std::string_view, 15> kPartNames = {
    "pelvis",          "torso",           "head",           "left_upper_arm", "right_upper_arm",
    "left_lower_arm",  "right_lower_arm", "left_hand",      "right_hand",     "left_upper_leg",
    "right_upper_leg", "left_lower_leg",  "right_lower_leg", "left_foot",     "right_foot"};

constexpr std::array<std::string_view, 15> kMarkerNames = {
    "pelvis",        "left_hip",       "right_hip",  "left_knee",   "right_knee",
    "left_ankle",    "right_ankle",    "left_shoulder", "right_shoulder", "left_elbow",
    "right_elbow",   "left_wrist",     "right_wrist", "neck",        "head_top"};

// The part frame's x axis is the first of the bone joint's own x, y, z axes that is further than
// this (as |cos|) from the bone; one of three orthogonal axes always is, since their squared
// cosines sum to 1 and 3 · 0.6² > 1.
constexpr double kXAxisMaxCos = 0.6;
constexpr int kMaxRegions = 0xFFFF;   // a label keeps the region in 16 bits

int index_of(std::span<const std::string_view> names, std::string_view name) {
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : static_cast<int>(it - names.begin());
}

std::string joined(std::span<const std::string_view> names) {
  std::string out;
  for (auto n : names) out += (out.empty() ? "" : ", ") + std::string(n);
  return out;
}

// Reads one mapping document, reporting every problem as "file:line: key: what".
class MappingReader {
public:
  MappingReader(const Skeleton& skeleton, std::filesystem::path file) : skeleton_(skeleton), file_(std::move(file)) {}

  BodyModel read(std::string_view text) {
    const YAML::Node root = load_yaml(text, file_);
    if (!root.IsMap()) fail_at(file_, root.IsNull() ? 0 : line(root), "a mapping file must be a YAML/JSON map");
    check_keys(root, "", {"family", "description", "grid", "parts", "markers", "roberts22"});

    BodyModel body;
    body.family = scalar(required(root, "family", ""), "family");
    SurfaceGrid default_grid;
    if (root["grid"]) default_grid = grid(root["grid"], "grid", default_grid);

    const YAML::Node parts = required(root, "parts", "");
    if (!parts.IsSequence()) fail(parts, "parts", "must be a list of parts");
    body.parts.resize(kPartNames.size());
    std::vector<bool> seen(kPartNames.size(), false);
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const std::string key = "parts[" + std::to_string(i) + "]";
      const YAML::Node node = parts[i];
      const std::string name = scalar(required(node, "name", key), key + ".name");
      const int index = index_of(kPartNames, name);
      if (index < 0) fail(node["name"], key + ".name", "unknown part '" + name + "' (one of " + joined(kPartNames) + ")");
      if (seen[static_cast<std::size_t>(index)]) fail(node["name"], key + ".name", "part '" + name + "' given twice");
      seen[static_cast<std::size_t>(index)] = true;
      body.parts[static_cast<std::size_t>(index)] = part(node, key, default_grid);
    }
    std::vector<std::string_view> missing;
    for (std::size_t p = 0; p < kPartNames.size(); ++p)
      if (!seen[p]) missing.push_back(kPartNames[p]);
    if (!missing.empty()) fail(parts, "parts", "missing part(s): " + joined(missing));

    body.markers = markers(root["markers"], body);
    if (root["roberts22"]) body.roberts22 = roberts22(root["roberts22"]);
    return body;
  }

private:
  static int line(const YAML::Node& node) { return node.Mark().line + 1; }

  [[noreturn]] void fail(const YAML::Node& node, const std::string& key, const std::string& message) const {
    fail_at(file_, node.IsDefined() ? line(node) : 0, key + ": " + message);
  }

  void check_keys(const YAML::Node& node, const std::string& where, std::initializer_list<std::string_view> known) {
    for (const auto& kv : node) {
      const std::string k = kv.first.Scalar();
      if (std::find(known.begin(), known.end(), k) == known.end()) {
        std::string list;
        for (auto n : known) list += (list.empty() ? "" : ", ") + std::string(n);
        fail(kv.first, where.empty() ? k : where + "." + k, "unknown key (known: " + list + ")");
      }
    }
  }

  YAML::Node required(const YAML::Node& node, const std::string& key, const std::string& where) const {
    if (!node.IsMap()) fail(node, where, "must be a map");
    const YAML::Node child = node[key];
    if (!child) fail(node, where.empty() ? key : where, "missing key '" + key + "'");
    return child;
  }

  std::string scalar(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar()) fail(node, key, "must be a single value");
    return node.Scalar();
  }

  double number(const YAML::Node& node, const std::string& key) const {
    double v = 0.0;
    if (!node.IsScalar() || !YAML::convert<double>::decode(node, v) || !std::isfinite(v))
      fail(node, key, "must be a finite number");
    return v;
  }

  double positive(const YAML::Node& node, const std::string& key) const {
    const double v = number(node, key);
    if (!(v > 0.0)) fail(node, key, "must be positive");
    return v;
  }

  int positive_int(const YAML::Node& node, const std::string& key) const {
    int v = 0;
    if (!node.IsScalar() || !YAML::convert<int>::decode(node, v) || v < 1) fail(node, key, "must be a whole number >= 1");
    return v;
  }

  template <int N>
  glm::vec<N, double> vector(const YAML::Node& node, const std::string& key) const {
    if (!node.IsSequence() || node.size() != N) fail(node, key, "must be a list of " + std::to_string(N) + " numbers");
    glm::vec<N, double> v(0.0);
    for (int i = 0; i < N; ++i) v[i] = number(node[i], key);
    return v;
  }

  int joint(const YAML::Node& node, const std::string& key) const {
    const std::string name = scalar(node, key);
    const int j = skeleton_.find(name);
    if (j < 0) fail(node, key, "no joint '" + name + "' in the skeleton");
    return j;
  }

  SurfaceGrid grid(const YAML::Node& node, const std::string& key, SurfaceGrid g) {
    if (!node.IsMap()) fail(node, key, "must be a map with l_divisions and theta_divisions");
    check_keys(node, key, {"l_divisions", "theta_divisions"});
    if (node["l_divisions"]) g.l_divisions = positive_int(node["l_divisions"], key + ".l_divisions");
    if (node["theta_divisions"]) g.theta_divisions = positive_int(node["theta_divisions"], key + ".theta_divisions");
    // Checked here in 64 bits: region_count multiplies in int and would overflow first.
    if (static_cast<long long>(g.l_divisions) * g.theta_divisions + 2 > kMaxRegions)
      fail(node, key, "more than 65535 surface regions");
    return g;
  }

  // The vector from `bone` to `to` in the bone's file axes and units (rest pose: OFFSETs summed).
  glm::dvec3 chain_vector(int bone, const YAML::Node& node, const std::string& key) const {
    const std::string name = scalar(node, key);
    if (name == "end_site") {
      const auto& end = skeleton_.joints[static_cast<std::size_t>(bone)].end_site;
      if (!end) fail(node, key, "joint '" + skeleton_.joints[static_cast<std::size_t>(bone)].name + "' has no End Site");
      return *end;
    }
    const int target = joint(node, key);
    glm::dvec3 sum(0.0);
    for (int j = target; j != bone; j = skeleton_.joints[static_cast<std::size_t>(j)].parent) {
      if (j < 0)
        fail(node, key, "joint '" + name + "' is not below bone '" + skeleton_.joints[static_cast<std::size_t>(bone)].name + "'");
      sum += skeleton_.joints[static_cast<std::size_t>(j)].offset;
    }
    return sum;
  }

  Part part(const YAML::Node& node, const std::string& key, const SurfaceGrid& default_grid) {
    if (!node.IsMap()) fail(node, key, "must be a map");
    check_keys(node, key, {"name", "bone", "to", "x_axis", "kind", "radius0", "taper", "length", "offset", "grid"});
    Part part;
    part.name = scalar(node["name"], key + ".name");
    part.bone = joint(required(node, "bone", key), key + ".bone");

    const std::string kind = scalar(required(node, "kind", key), key + ".kind");
    if (kind == "cone") part.primitive.kind = PrimitiveKind::Cone;
    else if (kind == "ellipsoid") part.primitive.kind = PrimitiveKind::Ellipsoid;
    else if (kind == "box") part.primitive.kind = PrimitiveKind::Box;
    else fail(node["kind"], key + ".kind", "unknown primitive kind '" + kind + "' (cone, ellipsoid or box)");

    const YAML::Node radius = required(node, "radius0", key);
    part.primitive.radius0 = radius.IsSequence() ? vector<2>(radius, key + ".radius0")
                                                 : glm::dvec2(number(radius, key + ".radius0"));
    if (!(part.primitive.radius0.x > 0.0 && part.primitive.radius0.y > 0.0))
      fail(radius, key + ".radius0", "semi-axes must be positive");
    part.primitive.taper = 1.0;
    if (node["taper"]) {
      if (part.primitive.kind != PrimitiveKind::Cone) fail(node["taper"], key + ".taper", "only cones have a taper");
      part.primitive.taper = positive(node["taper"], key + ".taper");
    }

    // Bone direction (file axes of the bone joint) and, for joints and End Sites, its length.
    const YAML::Node to = required(node, "to", key);
    const bool explicit_direction = to.IsSequence();
    const glm::dvec3 along = explicit_direction ? vector<3>(to, key + ".to") : chain_vector(part.bone, to, key + ".to");
    if (!(glm::length(along) > 0.0)) fail(to, key + ".to", "gives a zero-length direction");
    const glm::dvec3 d = glm::normalize(along);

    glm::dvec3 x_file;
    if (node["x_axis"]) {
      x_file = vector<3>(node["x_axis"], key + ".x_axis");
    } else {
      for (int a = 0; a < 3; ++a)
        if (std::abs(d[a]) < kXAxisMaxCos) {
          x_file = glm::dvec3(0.0);
          x_file[a] = 1.0;
          break;
        }
    }
    const glm::dmat3& u = skeleton_.units.rotation;
    const glm::dvec3 z = glm::normalize(u * d);
    glm::dvec3 x = u * x_file;
    x -= glm::dot(x, z) * z;
    if (!(glm::length(x) > 1e-6)) fail(node["x_axis"] ? node["x_axis"] : node, key + ".x_axis", "must not be parallel to the bone");
    x = glm::normalize(x);
    const glm::dvec3 y = glm::cross(z, x);

    const glm::dvec3 offset = node["offset"] ? vector<3>(node["offset"], key + ".offset") : glm::dvec3(0.0);
    const glm::dvec3 origin = offset.x * x + offset.y * y + offset.z * z;
    part.offset = glm::dmat4(glm::dvec4(x, 0.0), glm::dvec4(y, 0.0), glm::dvec4(z, 0.0), glm::dvec4(origin, 1.0));

    const YAML::Node length = node["length"];
    if (length && !(length.IsScalar() && length.Scalar() == "auto")) {
      part.primitive.length = positive(length, key + ".length");
    } else {
      if (explicit_direction) fail(to, key + ".length", "'auto' needs `to` to be a joint or end_site");
      // Auto: the part ends level with the `to` point, wherever the offset starts it.
      part.primitive.length = skeleton_.units.scale * glm::length(along) - offset.z;
      if (!(part.primitive.length > 0.0))
        fail(length ? length : to, key + ".length", "'auto' gives no positive length (offset beyond the `to` point)");
    }

    part.grid = node["grid"] ? grid(node["grid"], key + ".grid", default_grid) : default_grid;
    if (region_count(part) > kMaxRegions) fail(node, key + ".grid", "more than 65535 surface regions");
    return part;
  }

  // Markers default to joints of the parts (hips = upper-leg bones, knees = lower-leg bones,
  // ankles = foot bones, shoulders/elbows/wrists likewise, pelvis = between the hips) and to the
  // end of the torso (neck) and head (head top) axes; the `markers` map overrides any of them.
  std::vector<MarkerSource> markers(const YAML::Node& node, const BodyModel& body) {
    const auto bone = [&body](std::string_view part) {
      return body.parts[static_cast<std::size_t>(index_of(kPartNames, part))].bone;
    };
    std::vector<MarkerSource> out(kMarkerNames.size());
    const auto joints = [&](std::string_view marker, std::vector<int> j) {
      out[static_cast<std::size_t>(index_of(kMarkerNames, marker))].joints = std::move(j);
    };
    joints("pelvis", {bone("left_upper_leg"), bone("right_upper_leg")});
    for (std::string_view side : {"left", "right"}) {
      const std::string s(side);
      joints(s + "_hip", {bone(s + "_upper_leg")});
      joints(s + "_knee", {bone(s + "_lower_leg")});
      joints(s + "_ankle", {bone(s + "_foot")});
      joints(s + "_shoulder", {bone(s + "_upper_arm")});
      joints(s + "_elbow", {bone(s + "_lower_arm")});
      joints(s + "_wrist", {bone(s + "_hand")});
    }
    out[static_cast<std::size_t>(index_of(kMarkerNames, "neck"))] = {{}, index_of(kPartNames, "torso"), 1.0};
    out[static_cast<std::size_t>(index_of(kMarkerNames, "head_top"))] = {{}, index_of(kPartNames, "head"), 1.0};
    if (!node) return out;

    if (!node.IsMap()) fail(node, "markers", "must be a map from marker names to sources");
    for (const auto& kv : node) {
      const std::string name = kv.first.Scalar();
      const std::string key = "markers." + name;
      const int m = index_of(kMarkerNames, name);
      if (m < 0) fail(kv.first, key, "unknown marker (one of " + joined(kMarkerNames) + ")");
      const YAML::Node src = kv.second;
      if (!src.IsMap()) fail(src, key, "must be a map with joint, joints or part");
      check_keys(src, key, {"joint", "joints", "part", "l"});
      MarkerSource marker;
      if (src["joint"]) {
        marker.joints = {joint(src["joint"], key + ".joint")};
      } else if (src["joints"]) {
        if (!src["joints"].IsSequence() || src["joints"].size() == 0)
          fail(src["joints"], key + ".joints", "must be a non-empty list of joint names");
        for (const auto& j : src["joints"]) marker.joints.push_back(joint(j, key + ".joints"));
      } else if (src["part"]) {
        const std::string part = scalar(src["part"], key + ".part");
        marker.part = index_of(kPartNames, part);
        if (marker.part < 0) fail(src["part"], key + ".part", "unknown part '" + part + "'");
        if (src["l"]) marker.l = number(src["l"], key + ".l");
      } else {
        fail(src, key, "needs one of joint, joints or part");
      }
      out[static_cast<std::size_t>(m)] = std::move(marker);
    }
    return out;
  }

  std::vector<Dof> roberts22(const YAML::Node& node) {
    constexpr std::size_t kRoberts22 = 22;
    if (!node.IsSequence() || node.size() != kRoberts22)
      fail(node, "roberts22", "must be a list of exactly 22 DOFs");
    std::vector<Dof> dofs;
    std::set<int> used;
    const auto claim = [&](int channel, const YAML::Node& where, const std::string& key) {
      if (!used.insert(channel).second) fail(where, key, "drives a channel another DOF already drives");
    };
    for (std::size_t i = 0; i < node.size(); ++i) {
      const std::string key = "roberts22[" + std::to_string(i) + "]";
      const YAML::Node entry = node[i];
      if (!entry.IsMap()) fail(entry, key, "must be a map");
      check_keys(entry, key, {"joint", "channel", "hinge", "limits"});
      const int j = joint(required(entry, "joint", key), key + ".joint");
      const Joint& jt = skeleton_.joints[static_cast<std::size_t>(j)];
      Dof dof;
      if (entry["channel"] && !entry["hinge"]) {
        const std::string ch = scalar(entry["channel"], key + ".channel");
        const auto c = parse_channel(ch);
        const auto it = c ? std::find(jt.channels.begin(), jt.channels.end(), *c) : jt.channels.end();
        if (it == jt.channels.end()) fail(entry["channel"], key + ".channel", "joint '" + jt.name + "' has no channel '" + ch + "'");
        dof.name = jt.name + "." + ch;
        dof.channel = jt.first_channel + static_cast<int>(it - jt.channels.begin());
        dof.angular = is_rotation(*c);
        claim(dof.channel, entry, key);
      } else if (entry["hinge"] && !entry["channel"]) {
        const glm::dvec3 axis = vector<3>(entry["hinge"], key + ".hinge");
        if (!(glm::length(axis) > 0.0)) fail(entry["hinge"], key + ".hinge", "axis must not be zero");
        Hinge h;
        h.axis = glm::normalize(axis);
        int n = 0;
        for (std::size_t c = 0; c < jt.channels.size(); ++c)
          if (is_rotation(jt.channels[c])) {
            if (n == 3) break;
            h.channels[static_cast<std::size_t>(n)] = jt.first_channel + static_cast<int>(c);
            h.axes[static_cast<std::size_t>(n)] = static_cast<int>(jt.channels[c]) - static_cast<int>(Channel::Xrotation);
            ++n;
          }
        if (n != 3 || h.axes[0] == h.axes[1] || h.axes[1] == h.axes[2] || h.axes[0] == h.axes[2])
          fail(entry["hinge"], key + ".hinge", "joint '" + jt.name + "' needs three rotation channels about X, Y and Z");
        for (int c : h.channels) claim(c, entry, key);
        dof.name = jt.name + ".hinge";
        dof.hinge = h;
        dof.angular = true;
      } else {
        fail(entry, key, "needs exactly one of channel or hinge");
      }
      if (entry["limits"]) {
        const glm::dvec2 lim = vector<2>(entry["limits"], key + ".limits");
        if (!(lim.x <= lim.y)) fail(entry["limits"], key + ".limits", "lower limit above upper");
        dof.lower = lim.x;
        dof.upper = lim.y;
      }
      dofs.push_back(std::move(dof));
    }
    return dofs;
  }

  const Skeleton& skeleton_;
  std::filesystem::path file_;
};

// Every joint name a mapping refers to exists in the skeleton (family detection).
bool names_resolve(const Skeleton& skeleton, const YAML::Node& node) {
  if (node.IsMap()) {
    for (const auto& kv : node) {
      const std::string k = kv.first.Scalar();
      if ((k == "bone" || k == "joint") && kv.second.IsScalar() && skeleton.find(kv.second.Scalar()) < 0) return false;
      if (k == "to" && kv.second.IsScalar() && kv.second.Scalar() != "end_site" && skeleton.find(kv.second.Scalar()) < 0)
        return false;
      if (k == "joints" && kv.second.IsSequence())
        for (const auto& j : kv.second)
          if (skeleton.find(j.Scalar()) < 0) return false;
      if (!names_resolve(skeleton, kv.second)) return false;
    }
  } else if (node.IsSequence()) {
    for (const auto& child : node)
      if (!names_resolve(skeleton, child)) return false;
  }
  return true;
}

const BuiltinMapping* detect_builtin(const Skeleton& skeleton) {
  for (const auto& m : builtin_mappings())
    if (names_resolve(skeleton, YAML::Load(std::string(m.text)))) return &m;
  return nullptr;
}

}  // namespace

std::span<const std::string_view> standard_part_names() { return kPartNames; }
std::span<const std::string_view> humaneva_marker_names() { return kMarkerNames; }

int region_count(const Part& part) {
  const int side = part.grid.l_divisions * part.grid.theta_divisions;
  return part.primitive.kind == PrimitiveKind::Ellipsoid ? side : side + 2;
}

int BodyModel::find(std::string_view part_name) const {
  for (std::size_t p = 0; p < parts.size(); ++p)
    if (parts[p].name == part_name) return static_cast<int>(p);
  return -1;
}

int BodyModel::atomic_region_count() const {
  int n = 0;
  for (const auto& p : parts) n += region_count(p);
  return n;
}

int BodyModel::region_base(int part) const {
  if (part < 0 || part >= static_cast<int>(parts.size()))
    throw std::out_of_range("BodyModel::region_base: no part " + std::to_string(part));
  int base = 0;
  for (int p = 0; p < part; ++p) base += region_count(parts[static_cast<std::size_t>(p)]);
  return base;
}

int BodyModel::dense_region(std::uint32_t label) const {
  if (label == kBackgroundLabel) return -1;
  const int part = label_part(label), region = label_region(label);
  if (part < 0 || part >= static_cast<int>(parts.size()) || region >= region_count(parts[static_cast<std::size_t>(part)]))
    throw std::out_of_range("BodyModel::dense_region: label " + std::to_string(label) + " names no region");
  return region_base(part) + region;
}

void BodyModel::part_transforms(const Skeleton& skeleton, std::span<const double> frame,
                                std::span<glm::dmat4> out) const {
  if (out.size() != parts.size()) throw std::invalid_argument("BodyModel::part_transforms: out.size() != parts.size()");
  std::vector<glm::dmat4> world(skeleton.joints.size());
  forward_kinematics_metric(skeleton, frame, world);
  for (std::size_t p = 0; p < parts.size(); ++p) out[p] = world.at(static_cast<std::size_t>(parts[p].bone)) * parts[p].offset;
}

BodyModel parse_body_mapping(const Skeleton& skeleton, std::string_view text,
                             const std::filesystem::path& name_for_errors) {
  return MappingReader(skeleton, name_for_errors).read(text);
}

BodyModel build_body_model(const Skeleton& skeleton, const std::filesystem::path& mapping_file) {
  if (mapping_file.empty()) return build_body_model(skeleton);
  return parse_body_mapping(skeleton, read_text_file(mapping_file, text_kind::kBodyMapping), mapping_file);
}

BodyModel build_body_model(const Skeleton& skeleton) {
  if (const BuiltinMapping* m = detect_builtin(skeleton))
    return parse_body_mapping(skeleton, m->text, std::string("built-in ") + std::string(m->file_name));
  return parse_body_mapping(skeleton, body_mapping_text(skeleton), "automatic body mapping");
}

std::string body_mapping_text(const Skeleton& skeleton) {
  if (const BuiltinMapping* m = detect_builtin(skeleton)) return std::string(m->text);
  // Derived when the file was read, from its whole motion; else (a skeleton built in code, or one
  // that is not humanoid, which this then refuses) from the rest pose.
  return skeleton.auto_mapping.empty() ? auto_body_mapping(skeleton, {}) : skeleton.auto_mapping;
}

std::string detect_skeleton_family(const Skeleton& skeleton) {
  const BuiltinMapping* m = detect_builtin(skeleton);
  return m == nullptr ? std::string(kAutoFamily) : std::string(m->family);
}

std::vector<glm::dvec3> humaneva_markers(const Skeleton& skeleton, const BodyModel& body,
                                         std::span<const double> frame) {
  if (body.markers.size() != kMarkerNames.size())
    throw Error("body model '" + body.family + "' has no HumanEva markers");
  std::vector<glm::dmat4> world(skeleton.joints.size());
  forward_kinematics_metric(skeleton, frame, world);
  std::vector<glm::dvec3> out;
  out.reserve(body.markers.size());
  for (const auto& m : body.markers) {
    if (m.part >= 0) {
      const Part& part = body.parts.at(static_cast<std::size_t>(m.part));
      const glm::dmat4 t = world.at(static_cast<std::size_t>(part.bone)) * part.offset;
      out.emplace_back(t * glm::dvec4(0.0, 0.0, m.l * part.primitive.length, 1.0));
    } else {
      glm::dvec3 sum(0.0);
      for (int j : m.joints) sum += glm::dvec3(world.at(static_cast<std::size_t>(j))[3]);
      out.push_back(sum / static_cast<double>(m.joints.size()));
    }
  }
  return out;
}

}  // namespace hypotrack
