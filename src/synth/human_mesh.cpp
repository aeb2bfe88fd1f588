#include "hypotrack/synth/human_mesh.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "hypotrack/util/error.hpp"
#include "hypotrack/util/text_file.hpp"

namespace hypotrack {
namespace {

constexpr double kMetresPerUnit = 0.1;   // MakeHuman units are decimetres

std::string read_text(const std::filesystem::path& path) { return read_text_file(path, text_kind::kMesh); }

nlohmann::json read_json(const std::filesystem::path& path) {
  try {
    return nlohmann::json::parse(read_text(path));
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("{}: not valid JSON ({})", path.string(), e.what()));
  }
}

double parse_double(std::string_view s, const std::filesystem::path& file, int line) {
  double v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc{}) fail_at(file, line, fmt::format("'{}' is not a number", s));
  return v;
}

std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

// Calls f(line_number, line) for every line of `text`.
template <class F>
void for_each_line(std::string_view text, F&& f) {
  int number = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    f(++number, text.substr(pos, end - pos));
    pos = end + 1;
  }
}

void read_obj(const std::filesystem::path& path, HumanMesh& mesh) {
  const std::string text = read_text(path);
  std::string group;
  for_each_line(text, [&](int line, std::string_view s) {
    if (s.starts_with("v ")) {
      const auto w = split_words(s);
      if (w.size() < 4) fail_at(path, line, "a vertex needs three coordinates");
      mesh.rest.emplace_back(parse_double(w[1], path, line) * kMetresPerUnit, parse_double(w[2], path, line) * kMetresPerUnit,
                             parse_double(w[3], path, line) * kMetresPerUnit);
    } else if (s.starts_with("g ")) {
      group = std::string(split_words(s).at(1));
    } else if (s.starts_with("f ") && group == "body") {
      const auto w = split_words(s);
      std::vector<unsigned> idx;
      for (std::size_t k = 1; k < w.size(); ++k) {
        const std::string_view v = w[k].substr(0, w[k].find('/'));
        unsigned i = 0;
        const auto r = std::from_chars(v.data(), v.data() + v.size(), i);
        if (r.ec != std::errc{} || i == 0 || i > mesh.rest.size()) fail_at(path, line, fmt::format("bad vertex index '{}'", v));
        idx.push_back(i - 1);
      }
      if (idx.size() < 3) fail_at(path, line, "a face needs three vertices");
      for (std::size_t k = 1; k + 1 < idx.size(); ++k) mesh.triangles.emplace_back(idx[0], idx[k], idx[k + 1]);
    }
  });
  if (mesh.triangles.empty()) throw Error(fmt::format("{}: no faces in group 'body'", path.string()));
}

void read_rig(const std::filesystem::path& path, HumanMesh& mesh) {
  const nlohmann::json j = read_json(path);
  try {
    for (const auto& [name, cube] : j.at("joints").items()) {
      mesh.joint_names.push_back(name);
      std::vector<int> verts = cube.get<std::vector<int>>();
      for (int v : verts)
        if (v < 0 || static_cast<std::size_t>(v) >= mesh.rest.size())
          throw Error(fmt::format("{}: joint '{}' names vertex {} outside the mesh", path.string(), name, v));
      if (verts.empty()) throw Error(fmt::format("{}: joint '{}' has no vertices", path.string(), name));
      mesh.joint_vertices.push_back(std::move(verts));
    }
    // Order bones so that parents precede children.
    std::map<std::string, nlohmann::json> pending;
    for (const auto& [name, bone] : j.at("bones").items()) pending.emplace(name, bone);
    while (!pending.empty()) {
      bool progressed = false;
      for (auto it = pending.begin(); it != pending.end();) {
        const auto& b = it->second;
        const std::string parent = b.at("parent").is_null() ? "" : b.at("parent").get<std::string>();
        const int p = parent.empty() ? -1 : mesh.find_bone(parent);
        if (!parent.empty() && p < 0) {
          ++it;
          continue;
        }
        RigBone bone{it->first, p, b.at("head").get<std::string>(), b.at("tail").get<std::string>()};
        if (mesh.find_joint(bone.head) < 0 || mesh.find_joint(bone.tail) < 0)
          throw Error(fmt::format("{}: bone '{}' names an unknown joint", path.string(), bone.name));
        mesh.bones.push_back(std::move(bone));
        it = pending.erase(it);
        progressed = true;
      }
      if (!progressed) throw Error(fmt::format("{}: bone '{}' has an unknown parent", path.string(), pending.begin()->first));
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("{}: {}", path.string(), e.what()));
  }
}

void read_weights(const std::filesystem::path& path, HumanMesh& mesh) {
  const nlohmann::json j = read_json(path);
  mesh.weights.assign(mesh.rest.size(), {});
  try {
    for (const auto& [name, list] : j.at("weights").items()) {
      const int bone = mesh.find_bone(name);
      if (bone < 0) throw Error(fmt::format("{}: weights for unknown bone '{}'", path.string(), name));
      for (const auto& e : list) {
        const int v = e.at(0).get<int>();
        if (v < 0 || static_cast<std::size_t>(v) >= mesh.rest.size())
          throw Error(fmt::format("{}: bone '{}' weights vertex {} outside the mesh", path.string(), name, v));
        mesh.weights[static_cast<std::size_t>(v)].emplace_back(bone, e.at(1).get<double>());
      }
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("{}: {}", path.string(), e.what()));
  }
  // The file's sums range from 0.32 to 1.67 (README): normalise per vertex.
  for (std::size_t v = 0; v < mesh.weights.size(); ++v) {
    double sum = 0;
    for (const auto& [b, w] : mesh.weights[v]) sum += w;
    if (!(sum > 0)) throw Error(fmt::format("{}: vertex {} has no skin weight", path.string(), v));
    for (auto& [b, w] : mesh.weights[v]) w /= sum;
  }
}

}  // namespace

int HumanMesh::find_bone(std::string_view name) const {
  for (std::size_t i = 0; i < bones.size(); ++i)
    if (bones[i].name == name) return static_cast<int>(i);
  return -1;
}

int HumanMesh::find_joint(std::string_view name) const {
  const auto it = std::find(joint_names.begin(), joint_names.end(), name);
  return it == joint_names.end() ? -1 : static_cast<int>(it - joint_names.begin());
}

glm::dvec3 HumanMesh::joint_position(int joint) const {
  glm::dvec3 sum(0.0);
  const auto& verts = joint_vertices.at(static_cast<std::size_t>(joint));
  for (int v : verts) sum += rest[static_cast<std::size_t>(v)];
  return sum / static_cast<double>(verts.size());
}

HumanMesh load_human_mesh(const std::filesystem::path& dir) {
  HumanMesh mesh;
  read_obj(dir / "base.obj", mesh);
  read_rig(dir / "default.mhskel", mesh);
  read_weights(dir / "default_weights.mhw", mesh);
  return mesh;
}

std::vector<std::string> morph_target_names(const std::filesystem::path& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir / "targets", ec))
    if (e.path().extension() == ".target") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

void apply_morph_target(HumanMesh& mesh, const std::filesystem::path& dir, const std::string& name, double weight) {
  const std::filesystem::path path = dir / "targets" / (name + ".target");
  if (!std::filesystem::exists(path))
    throw Error(fmt::format("{}: no such morph target (see {})", path.string(), (dir / "targets").string()));
  const std::string text = read_text(path);
  for_each_line(text, [&](int line, std::string_view s) {
    const auto w = split_words(s);
    if (w.empty() || w[0].starts_with("#")) return;
    if (w.size() != 4) fail_at(path, line, "expected 'index dx dy dz'");
    std::size_t v = 0;
    const auto r = std::from_chars(w[0].data(), w[0].data() + w[0].size(), v);
    if (r.ec != std::errc{} || v >= mesh.rest.size()) fail_at(path, line, fmt::format("bad vertex index '{}'", w[0]));
    mesh.rest[v] += weight * kMetresPerUnit *
                    glm::dvec3(parse_double(w[1], path, line), parse_double(w[2], path, line), parse_double(w[3], path, line));
  });
}

}  // namespace hypotrack
