#include "hypotrack/io/calibration.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fmt/format.h>
#include <map>
#include <optional>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/persistence.hpp>
#include <set>
#include <sstream>
#include <string_view>

#include "hypotrack/model/skeleton.hpp"
#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/text_file.hpp"

namespace hypotrack {
namespace {

// OpenCV puts pixel centres at integers, hypotrack at half-integers.
constexpr double kPixelCentre = 0.5;
// Calibration matrices are at most 3x3 (or 5x1); anything beyond this is not a calibration.
constexpr int kMaxMatrixSide = 16;
// Image sides, in pixels: far beyond any camera, small enough that sizes stay exact in int.
constexpr double kMaxImageSide = 1 << 16;

// ---- OpenCV FileStorage YAML --------------------------------------------------------------

class CameraNode {
public:
  CameraNode(const std::filesystem::path& file, const cv::FileNode& node, int index)
      : file_(file), node_(node), who_(fmt::format("camera #{}", index + 1)) {}

  [[noreturn]] void fail(const std::string& what) const { fail_at(file_, 0, who_ + ": " + what); }
  void name_is(const std::string& name) { who_ = fmt::format("camera '{}'", name); }

  cv::FileNode key(const char* name) const {
    cv::FileNode n = node_[name];
    if (n.empty() || n.isNone()) fail(fmt::format("missing key '{}'", name));
    return n;
  }
  std::string string(const char* name) const {
    const cv::FileNode n = key(name);
    if (!n.isString()) fail(fmt::format("'{}' must be a string", name));
    return n.string();
  }
  int integer(const char* name) const {
    const cv::FileNode n = key(name);
    if (!n.isInt()) fail(fmt::format("'{}' must be an integer", name));
    return static_cast<int>(n);
  }
  // An opencv-matrix of one of the given shapes (rows, cols), as CV_64F.
  cv::Mat matrix(const char* name, std::initializer_list<std::pair<int, int>> shapes) const {
    const cv::FileNode n = key(name);
    // OpenCV allocates rows × cols before it reads the data, so bound the header first.
    if (n.isMap()) {
      const cv::FileNode rows = n["rows"], cols = n["cols"];
      if (!rows.isInt() || !cols.isInt() || static_cast<int>(rows) < 0 || static_cast<int>(rows) > kMaxMatrixSide ||
          static_cast<int>(cols) < 0 || static_cast<int>(cols) > kMaxMatrixSide)
        fail(fmt::format("'{}' must have whole rows and cols of 0 to {}", name, kMaxMatrixSide));
    }
    cv::Mat m;
    try {
      if (n.isMap()) n >> m;
    } catch (const cv::Exception& e) {
      fail(fmt::format("'{}' is not a valid opencv-matrix: {}", name, e.err));
    }
    if (m.empty()) fail(fmt::format("'{}' must be an opencv-matrix (rows, cols, dt, data)", name));
    std::string expected;
    for (auto [rows, cols] : shapes) {
      if (m.rows == rows && m.cols == cols) {
        cv::Mat d;
        m.convertTo(d, CV_64F);
        for (double v : cv::Mat_<double>(d))
          if (!std::isfinite(v)) fail(fmt::format("'{}' holds a non-finite value", name));
        return d;
      }
      expected += fmt::format("{}{}x{}", expected.empty() ? "" : " or ", rows, cols);
    }
    fail(fmt::format("'{}' is {}x{}, expected {}", name, m.rows, m.cols, expected));
  }
  bool has(const char* name) const {
    const cv::FileNode n = node_[name];
    return !n.empty() && !n.isNone();
  }

private:
  const std::filesystem::path& file_;
  cv::FileNode node_;
  std::string who_;
};

Camera read_camera(const std::filesystem::path& file, const cv::FileNode& node, int index) {
  CameraNode in(file, node, index);
  if (!node.isMap()) in.fail("each entry of 'cameras' must be a map");
  Camera c;
  c.name = in.string("name");
  if (c.name.empty()) in.fail("'name' is empty");
  in.name_is(c.name);
  c.width = in.integer("image_width");
  c.height = in.integer("image_height");
  if (c.width > kMaxImageSide || c.height > kMaxImageSide)
    in.fail(fmt::format("image size {}x{} is beyond {} pixels per side", c.width, c.height, kMaxImageSide));
  c.orthographic = in.has("orthographic") && in.integer("orthographic") != 0;

  const cv::Mat_<double> k = in.matrix("camera_matrix", {{3, 3}});
  if (k(0, 1) != 0.0) in.fail("camera_matrix has a skew term, which hypotrack does not model");
  if (k(1, 0) != 0.0 || k(2, 0) != 0.0 || k(2, 1) != 0.0 || k(2, 2) != 1.0)
    in.fail("camera_matrix is not of the form [fx 0 cx; 0 fy cy; 0 0 1]");
  c.fx = k(0, 0);
  c.fy = k(1, 1);
  c.cx = k(0, 2) + kPixelCentre;
  c.cy = k(1, 2) + kPixelCentre;

  const cv::Mat_<double> d = in.matrix("distortion_coefficients", {{5, 1}, {1, 5}, {4, 1}, {1, 4}});
  std::copy(d.begin(), d.end(), c.distortion.begin());

  cv::Mat_<double> r = in.matrix("rotation", {{3, 3}, {3, 1}, {1, 3}});
  if (r.total() == 3) {  // a Rodrigues vector, as cv::calibrateCamera returns it
    cv::Mat_<double> m;
    cv::Rodrigues(r.reshape(1, 3), m);
    r = m;
  }
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 3; ++col) c.R[col][row] = r(row, col);
  const cv::Mat_<double> t = in.matrix("translation", {{3, 1}, {1, 3}});
  c.t = {t(0), t(1), t(2)};
  validate(c, file.string());
  return c;
}

// ---- a minimal XML reader, enough for calibration files ----------------------------------
// Elements, attributes, comments, processing instructions and the five predefined entities;
// character data is skipped (Qualisys keeps everything in attributes).

struct XmlElement {
  std::string name;
  int line = 0;
  std::map<std::string, std::string> attributes;
  std::vector<XmlElement> children;

  const XmlElement* child(std::string_view n) const {
    for (const auto& c : children)
      if (c.name == n) return &c;
    return nullptr;
  }
};

class XmlReader {
public:
  static constexpr int kMaxDepth = 64;

  XmlReader(std::string_view text, const std::filesystem::path& file) : text_(text), file_(file) {}

  XmlElement document() {
    std::optional<XmlElement> root;
    for (;;) {
      skip_text();
      if (at_end()) break;
      if (skip_markup()) continue;
      if (text_.substr(pos_, 2) == "</") fail("closing tag without an opening one");
      if (root) fail("more than one root element");
      root = element(1);
    }
    if (!root) fail_at(file_, 0, "not a Qualisys calibration: no XML element found");
    return std::move(*root);
  }

private:
  [[noreturn]] void fail(const std::string& what) { fail_at(file_, line_at(pos_), what); }

  int line_at(std::size_t pos) {
    // Errors and elements come in increasing order, so counting newlines runs forward only.
    if (pos < counted_pos_) {
      counted_pos_ = 0;
      counted_line_ = 1;
    }
    counted_line_ += static_cast<int>(std::count(text_.begin() + counted_pos_, text_.begin() + pos, '\n'));
    counted_pos_ = pos;
    return counted_line_;
  }
  bool at_end() const { return pos_ >= text_.size(); }
  bool starts(std::string_view s) const { return text_.substr(pos_, s.size()) == s; }
  void skip_space() {
    while (!at_end() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
  }
  void skip_text() {
    while (!at_end() && text_[pos_] != '<') ++pos_;
  }
  void skip_past(std::string_view end, const char* what) {
    const auto e = text_.find(end, pos_);
    if (e == std::string_view::npos) fail(fmt::format("unterminated {}", what));
    pos_ = e + end.size();
  }
  // Comments, <?...?> and <!...> declarations; true when one was skipped.
  bool skip_markup() {
    if (starts("<!--")) return skip_past("-->", "comment"), true;
    if (starts("<?")) return skip_past("?>", "processing instruction"), true;
    if (starts("<![CDATA[")) return skip_past("]]>", "CDATA section"), true;
    if (starts("<!")) return skip_past(">", "declaration"), true;
    return false;
  }
  static bool name_char(char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' || c == ':';
  }
  std::string name() {
    const auto start = pos_;
    while (!at_end() && name_char(text_[pos_])) ++pos_;
    if (pos_ == start) fail("expected a name");
    return std::string(text_.substr(start, pos_ - start));
  }
  std::string decode(std::string_view raw) {
    static const std::pair<std::string_view, char> entities[] = {
        {"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}};
    std::string out;
    for (std::size_t i = 0; i < raw.size();) {
      if (raw[i] != '&') {
        out += raw[i++];
        continue;
      }
      bool known = false;
      for (auto [entity, c] : entities)
        if (raw.substr(i, entity.size()) == entity) {
          out += c;
          i += entity.size();
          known = true;
          break;
        }
      if (!known) fail("unsupported character reference in an attribute value");
    }
    return out;
  }
  XmlElement element(int depth) {
    XmlElement e;
    e.line = line_at(pos_);
    // Qualisys files nest 4 levels; the bound keeps the recursive reader off the end of the stack.
    if (depth > kMaxDepth) fail(fmt::format("elements nested deeper than {} levels", kMaxDepth));
    ++pos_;  // '<'
    e.name = name();
    for (;;) {
      skip_space();
      if (at_end()) fail(fmt::format("unterminated tag <{}>", e.name));
      if (starts("/>")) {
        pos_ += 2;
        return e;
      }
      if (text_[pos_] == '>') {
        ++pos_;
        break;
      }
      const std::string key = name();
      skip_space();
      if (at_end() || text_[pos_] != '=') fail(fmt::format("attribute '{}' of <{}> has no value", key, e.name));
      ++pos_;
      skip_space();
      if (at_end() || (text_[pos_] != '"' && text_[pos_] != '\''))
        fail(fmt::format("attribute '{}' of <{}> must be quoted", key, e.name));
      const char quote = text_[pos_++];
      const auto end = text_.find(quote, pos_);
      if (end == std::string_view::npos) fail(fmt::format("unterminated value of attribute '{}'", key));
      std::string value = decode(text_.substr(pos_, end - pos_));
      pos_ = end + 1;
      if (!e.attributes.emplace(key, std::move(value)).second)
        fail(fmt::format("attribute '{}' repeated in <{}>", key, e.name));
    }
    for (;;) {
      skip_text();
      if (at_end()) fail_at(file_, e.line, fmt::format("<{}> is never closed", e.name));
      if (skip_markup()) continue;
      if (starts("</")) {
        pos_ += 2;
        const std::string closing = name();
        if (closing != e.name) fail(fmt::format("</{}> closes <{}> from line {}", closing, e.name, e.line));
        skip_space();
        if (at_end() || text_[pos_] != '>') fail(fmt::format("unterminated closing tag </{}>", closing));
        ++pos_;
        return e;
      }
      e.children.push_back(element(depth + 1));
    }
  }

  std::string_view text_;
  const std::filesystem::path& file_;
  std::size_t pos_ = 0;
  std::size_t counted_pos_ = 0;
  int counted_line_ = 1;
};

// ---- Qualisys .qca --------------------------------------------------------------------------

class QcaCamera {
public:
  QcaCamera(const std::filesystem::path& file, const XmlElement& camera) : file_(file), camera_(camera) {
    const auto serial = camera.attributes.find("serial");
    who_ = serial != camera.attributes.end() ? fmt::format("camera '{}'", serial->second)
                                             : std::string("camera without a serial");
  }

  [[noreturn]] void fail(int line, const std::string& what) const { fail_at(file_, line, who_ + ": " + what); }

  const XmlElement& child(const char* name) const {
    const XmlElement* c = camera_.child(name);
    if (!c) fail(camera_.line, fmt::format("missing <{}>", name));
    return *c;
  }
  double number(const XmlElement& e, const char* key) const {
    const auto it = e.attributes.find(key);
    if (it == e.attributes.end()) fail(e.line, fmt::format("<{}> has no attribute '{}'", e.name, key));
    const std::string& s = it->second;
    double v = 0.0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v))
      fail(e.line, fmt::format("attribute '{}' of <{}> is not a finite number: \"{}\"", key, e.name, s));
    return v;
  }

private:
  const std::filesystem::path& file_;
  const XmlElement& camera_;
  std::string who_;
};

Camera convert_qca_camera(const std::filesystem::path& file, const XmlElement& element) {
  QcaCamera in(file, element);
  Camera c;
  const auto serial = element.attributes.find("serial");
  if (serial == element.attributes.end() || serial->second.empty()) in.fail(element.line, "no serial (camera name)");
  c.name = serial->second;

  // fov_video is the part of the sensor the video holds, in whole pixels, edges inclusive.
  const XmlElement& fov = in.child("fov_video");
  const double left = in.number(fov, "left"), top = in.number(fov, "top");
  const double right = in.number(fov, "right"), bottom = in.number(fov, "bottom");
  if (right < left || bottom < top) in.fail(fov.line, "fov_video is empty");
  if (left < 0 || top < 0 || right >= kMaxImageSide || bottom >= kMaxImageSide)
    in.fail(fov.line, fmt::format("fov_video reaches outside 0..{} pixels", kMaxImageSide - 1));
  c.width = static_cast<int>(right - left + 1);
  c.height = static_cast<int>(bottom - top + 1);

  // Intrinsics are in sensor sub-pixels of 1/64 pixel; the distortion terms are unitless
  // (applied to normalised coordinates, like OpenCV's), so they are taken as they are.
  constexpr double subpixels = 64.0;
  const XmlElement& intrinsic = in.child("intrinsic");
  if (in.number(intrinsic, "skew") != 0.0) in.fail(intrinsic.line, "a skewed sensor is not supported");
  c.fx = in.number(intrinsic, "focalLengthU") / subpixels;
  c.fy = in.number(intrinsic, "focalLengthV") / subpixels;
  c.cx = in.number(intrinsic, "centerPointU") / subpixels - left + kPixelCentre;
  c.cy = in.number(intrinsic, "centerPointV") / subpixels - top + kPixelCentre;
  c.distortion = {in.number(intrinsic, "radialDistortion1"), in.number(intrinsic, "radialDistortion2"),
                  in.number(intrinsic, "tangentalDistortion1"), in.number(intrinsic, "tangentalDistortion2"),
                  in.number(intrinsic, "radialDistortion3")};

  // Videos recorded below the sensor's 1080 lines (video_resolution="540p", ...) are the whole
  // field of view scaled down, as Pose2Sim reads it; scaling acts on continuous coordinates.
  if (const auto res = element.attributes.find("video_resolution"); res != element.attributes.end()) {
    int lines = 0;
    const std::string& v = res->second;
    const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), lines);
    if (ec != std::errc() || std::string_view(end, v.data() + v.size() - end) != "p" || lines <= 0 || lines > kMaxImageSide)
      in.fail(element.line, fmt::format("video_resolution \"{}\" is not of the form 1080p", v));
    const double scale = lines / 1080.0;
    c.width = static_cast<int>(std::lround(c.width * scale));
    c.height = static_cast<int>(std::lround(c.height * scale));
    c.fx *= scale;
    c.fy *= scale;
    c.cx *= scale;
    c.cy *= scale;
  }

  // transform: r_ij is the lab → Qualisys-camera rotation (row i, column j) and x y z the camera
  // position in mm. Qualisys cameras look along −z with y up; OpenCV's along +z with y down.
  const XmlElement& transform = in.child("transform");
  glm::dmat3 lab_to_qcam;
  static const char* keys[3][3] = {{"r11", "r12", "r13"}, {"r21", "r22", "r23"}, {"r31", "r32", "r33"}};
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 3; ++col) lab_to_qcam[col][row] = in.number(transform, keys[row][col]);
  const glm::dvec3 position_lab =
      glm::dvec3(in.number(transform, "x"), in.number(transform, "y"), in.number(transform, "z")) / 1000.0;
  const glm::dmat3 qcam_to_opencv(1, 0, 0, 0, -1, 0, 0, 0, -1);
  // Qualisys labs are Z up; hypotrack turns Z-up data −90° about X, (x, y, z) → (x, z, −y), as
  // for motion files, which keeps the frame right-handed.
  const glm::dmat3 lab_to_world = up_axis_rotation(2);
  c.R = qcam_to_opencv * lab_to_qcam * glm::transpose(lab_to_world);
  c.t = -(c.R * (lab_to_world * position_lab));
  validate(c, fmt::format("{}:{}", file.string(), element.line));
  return c;
}

// OpenCV 4.6's YAML reader spins for ever inside cv::FileStorage::Impl::open when its top-level
// collection ends before the text does and what follows starts with '-' but is not "---" (its
// document loop then never advances; found by fuzzing: "--- a: 1\n--\n-", "---\n - a:1\n--\n-",
// "...%:1\n-"). A calibration is one document whose top-level map starts at the beginning of a
// line, which then runs to the end (a later line at column 0 is a key of it or a parse error).
// So the text is refused unless, after the directive line: comments and blank lines aside, an
// optional lone "---", then a key at column 0; and no later line starts with "---", "..." or "%".
void check_structure(std::string_view text, const std::filesystem::path& path) {
  int line = 1;
  bool marker = false, root = false;
  for (std::size_t start = text.find('\n'); start != std::string_view::npos; start = text.find('\n', start)) {
    ++start;
    ++line;
    const std::string_view row = text.substr(start, text.find('\n', start) - start);
    const std::size_t first = row.find_first_not_of(" \t\r");
    if (first == std::string_view::npos || row[first] == '#') continue;
    const std::string_view rest = row.substr(first);
    const auto fail = [&](const char* why) { fail_at(path, line, std::string("malformed OpenCV YAML: ") + why); };
    if (rest.starts_with('%')) fail("a '%' directive is only allowed on the first line");
    if (rest.starts_with("...") || (rest.starts_with("---") && (marker || root)))
      fail("a calibration is one YAML document (no '---' or '...' after it starts)");
    if (rest.starts_with("---")) {
      const std::size_t after = rest.find_first_not_of(" \t\r", 3);
      if (after != std::string_view::npos && rest[after] != '#') fail("nothing may follow '---' on its line");
      marker = true;
    } else if (!root) {
      if (first != 0 || !(std::isalnum(static_cast<unsigned char>(rest[0])) || rest[0] == '_' || rest[0] == '"' || rest[0] == '\''))
        fail("the top level must be a map with 'cameras', starting at the beginning of a line");
      root = true;
    }
  }
}

}  // namespace

cv::Matx33d opencv_camera_matrix(const Camera& camera) {
  return {camera.fx, 0.0, camera.cx - kPixelCentre, 0.0, camera.fy, camera.cy - kPixelCentre, 0.0, 0.0, 1.0};
}

cv::Mat opencv_distortion(const Camera& camera) {
  cv::Mat d(1, 5, CV_64F);
  std::copy(camera.distortion.begin(), camera.distortion.end(), d.begin<double>());
  return d;
}

cv::Matx33d opencv_rotation(const Camera& camera) {
  cv::Matx33d r;
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 3; ++col) r(row, col) = camera.R[col][row];
  return r;
}

cv::Vec3d opencv_translation(const Camera& camera) { return {camera.t.x, camera.t.y, camera.t.z}; }

std::vector<Camera> read_calibration(const std::filesystem::path& path) {
  return parse_calibration(read_text_file(path, text_kind::kCalibration), path);
}

std::vector<Camera> parse_calibration(std::string_view text_view, const std::filesystem::path& path) {
  const std::string text(text_view);
  if (!(text.starts_with("%YAML:1.") || text.starts_with("%YAML 1.")))
    fail_at(path, 1, "not an OpenCV YAML calibration: the file must start with \"%YAML:1.0\"");
  check_structure(text, path);
  cv::FileStorage fs;
  try {
    fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  } catch (const cv::Exception& e) {
    fail_at(path, 0, "malformed OpenCV YAML: " + e.err);
  } catch (const std::exception& e) {
    // OpenCV's YAML reader lets some standard exceptions through (std::length_error, found by fuzzing).
    fail_at(path, 0, std::string("malformed OpenCV YAML: ") + e.what());
  }
  if (!fs.isOpened()) fail_at(path, 0, "malformed OpenCV YAML");
  // OpenCV asserts (throws) when a map key is looked up in anything else.
  if (!fs.root().isMap()) fail_at(path, 0, "malformed OpenCV YAML: the top level must be a map with 'cameras'");
  const cv::FileNode list = fs["cameras"];
  if (list.empty() || list.isNone()) fail_at(path, 0, "missing key 'cameras'");
  if (!list.isSeq()) fail_at(path, 0, "'cameras' must be a sequence");
  if (list.size() == 0) fail_at(path, 0, "'cameras' is empty");
  std::vector<Camera> cameras;
  std::set<std::string> names;
  for (int i = 0; i < static_cast<int>(list.size()); ++i) {
    cameras.push_back(read_camera(path, list[i], i));
    if (!names.insert(cameras.back().name).second)
      fail_at(path, 0, fmt::format("camera name '{}' appears twice", cameras.back().name));
  }
  return cameras;
}

void write_calibration(const std::filesystem::path& path, const std::vector<Camera>& cameras) {
  if (cameras.empty()) fail_at(path, 0, "no cameras to write");
  std::set<std::string> names;
  for (const auto& c : cameras) {
    validate(c, path.string());
    if (c.name.empty()) fail_at(path, 0, "every camera needs a name");
    if (!names.insert(c.name).second) fail_at(path, 0, fmt::format("camera name '{}' appears twice", c.name));
  }
  cv::FileStorage fs(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  fs.writeComment("hypotrack calibration: x_cam = R X_world + t, metres, world Y up; "
                  "OpenCV pixel convention (pixel centres at integers)");
  fs << "cameras" << "[";
  for (const auto& c : cameras) {
    fs << "{";
    fs << "name" << c.name << "image_width" << c.width << "image_height" << c.height;
    fs << "camera_matrix" << cv::Mat(opencv_camera_matrix(c));
    fs << "distortion_coefficients" << opencv_distortion(c).reshape(1, 5);
    fs << "rotation" << cv::Mat(opencv_rotation(c));
    fs << "translation" << cv::Mat(opencv_translation(c));
    fs << "orthographic" << (c.orthographic ? 1 : 0);
    fs << "}";
  }
  fs << "]";
  const std::string text = fs.releaseAndGetString();
  write_file_atomic(path, [&](std::ostream& out) { out << text; });
}

std::vector<Camera> import_qualisys(const std::filesystem::path& path) {
  return parse_qualisys(read_text_file(path, text_kind::kCalibration), path);
}

std::vector<Camera> parse_qualisys(std::string_view text, const std::filesystem::path& path) {
  const XmlElement root = XmlReader(text, path).document();
  if (root.name != "calibration")
    fail_at(path, root.line, fmt::format("not a Qualisys calibration: the root element is <{}>", root.name));
  const XmlElement* list = root.child("cameras");
  if (!list) fail_at(path, root.line, "no <cameras> element");
  std::vector<Camera> cameras;
  std::set<std::string> names;
  for (const auto& e : list->children) {
    if (e.name != "camera") continue;
    if (const auto active = e.attributes.find("active"); active != e.attributes.end() && active->second == "0") continue;
    cameras.push_back(convert_qca_camera(path, e));
    if (!names.insert(cameras.back().name).second)
      fail_at(path, e.line, fmt::format("camera serial '{}' appears twice", cameras.back().name));
  }
  if (cameras.empty()) fail_at(path, list->line, "no active <camera> in <cameras>");
  return cameras;
}

void fit_to_video(Camera& camera, int video_width, int video_height, const std::string& where) {
  if (video_width <= 0 || video_height <= 0 || video_width > camera.width || video_height > camera.height)
    throw Error(fmt::format("{}: camera '{}': the video ({}x{}) is larger than the calibrated field of view ({}x{})", where,
                            camera.name, video_width, video_height, camera.width, camera.height));
  // Any more missing is no crop but another size (a scaled copy): K would not fit it.
  if (camera.width - video_width > kMaxCropPixels || camera.height - video_height > kMaxCropPixels)
    throw Error(fmt::format("{}: camera '{}': the video is {}x{} but the camera is calibrated for {}x{} (a video may lack at "
                            "most {} pixels a side of the calibrated field of view); give a calibration of the video's size",
                            where, camera.name, video_width, video_height, camera.width, camera.height, kMaxCropPixels));
  camera.width = video_width;
  camera.height = video_height;
}

std::vector<Camera> read_cameras(const std::filesystem::path& path) {
  const std::string ext = path.extension().string();
  if (ext == ".yaml" || ext == ".yml" || ext == ".json") return read_calibration(path);
  return import_qualisys(path);
}

}  // namespace hypotrack
