#include "hypotrack/io/bvh.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fmt/format.h>
#include <sstream>
#include <stdexcept>
#include <string>

#include "hypotrack/model/auto_mapping.hpp"
#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/text_file.hpp"

namespace hypotrack {
namespace {

struct Token {
  std::string_view text;
  int line;
};

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

// Splits on blanks; braces are tokens of their own even when written against a word.
void tokenize(std::string_view line, int number, std::vector<Token>& out) {
  std::size_t i = 0;
  while (i < line.size()) {
    if (is_space(line[i])) {
      ++i;
    } else if (line[i] == '{' || line[i] == '}') {
      out.push_back({line.substr(i, 1), number});
      ++i;
    } else {
      std::size_t j = i;
      while (j < line.size() && !is_space(line[j]) && line[j] != '{' && line[j] != '}') ++j;
      out.push_back({line.substr(i, j - i), number});
      i = j;
    }
  }
}

class Parser {
public:
  // Human skeletons nest some 10 levels; the bound keeps the recursive reader off the end of
  // the stack on hostile input.
  static constexpr int kMaxDepth = 256;

  Parser(std::string_view text, const std::filesystem::path& file) : file_(file) {
    if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);  // UTF-8 byte order mark
    std::size_t start = 0;
    while (start <= text.size()) {
      const auto end = text.find('\n', start);
      lines_.push_back(text.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start));
      if (end == std::string_view::npos) break;
      start = end + 1;
    }
    // A final newline does not start another line.
    if (lines_.size() > 1 && trim(lines_.back()).empty()) lines_.pop_back();
  }

  BvhFile parse() {
    BvhFile bvh;
    read_hierarchy(bvh.skeleton);
    read_motion(bvh);
    bvh.skeleton.units = detect_unit_frame(bvh.skeleton, bvh.motion.values);
    bvh.skeleton.auto_mapping = imported_auto_mapping(bvh.skeleton, bvh.motion.values);
    return bvh;
  }

private:
  [[noreturn]] void fail(int line, std::string_view message) const { fail_at(file_, line, message); }
  int last_line() const { return static_cast<int>(lines_.size()); }

  // ---- HIERARCHY: tokens up to the line that starts with MOTION --------------------------
  void read_hierarchy(Skeleton& skeleton) {
    for (std::size_t i = 0; i < lines_.size(); ++i) {
      const auto line = trim(lines_[i]);
      if (line.substr(0, 6) == "MOTION" && (line.size() == 6 || is_space(line[6]))) {
        motion_line_ = i;
        break;
      }
      tokenize(line, static_cast<int>(i) + 1, tokens_);
    }
    expect("HIERARCHY");
    const auto& root = next("ROOT");
    if (root.text != "ROOT") fail(root.line, fmt::format("expected ROOT, found '{}'", root.text));
    read_joint(skeleton, -1, 1);
    if (pos_ < tokens_.size()) {
      const auto& t = tokens_[pos_];
      if (t.text == "}") fail(t.line, "unbalanced braces: '}' without a matching '{'");
      if (t.text == "ROOT") fail(t.line, "a second ROOT is not supported");
      fail(t.line, fmt::format("unexpected '{}' after the ROOT joint", t.text));
    }
    if (motion_line_ == std::string_view::npos) fail(last_line(), "truncated file: no MOTION section");
  }

  // Where the hierarchy ran out: at MOTION (braces left open) or at the end of the file.
  [[noreturn]] void fail_eof(std::string_view expected) const {
    if (motion_line_ != std::string_view::npos)
      fail(static_cast<int>(motion_line_) + 1,
           fmt::format("unbalanced braces: MOTION reached while expecting {}", expected));
    fail(last_line(), fmt::format("truncated file: end of file while expecting {}", expected));
  }

  const Token& next(std::string_view expected) {
    if (pos_ >= tokens_.size()) fail_eof(expected);
    return tokens_[pos_++];
  }

  void expect(std::string_view word) {
    const auto& t = next(fmt::format("'{}'", word));
    if (t.text != word) fail(t.line, fmt::format("expected '{}', found '{}'", word, t.text));
  }

  double number(std::string_view what) {
    const auto& t = next(what);
    return parse_number(t.text, t.line);
  }

  double parse_number(std::string_view s, int line) const {
    std::string_view digits = s;
    if (!digits.empty() && digits.front() == '+') digits.remove_prefix(1);  // from_chars rejects '+'
    double v = 0.0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v);
    if (ec == std::errc::result_out_of_range) fail(line, fmt::format("value out of range: '{}'", s));
    if (ec != std::errc() || end != digits.data() + digits.size() || digits.empty())
      fail(line, fmt::format("non-numeric value '{}'", s));
    if (!std::isfinite(v)) fail(line, fmt::format("non-finite value '{}'", s));
    if (std::abs(v) > kMaxBvhValue) fail(line, fmt::format("value '{}' is beyond ±{:g}", s, kMaxBvhValue));
    return v;
  }

  glm::dvec3 offset() {
    expect("OFFSET");
    glm::dvec3 o;
    for (int i = 0; i < 3; ++i) o[i] = number("an OFFSET value");
    return o;
  }

  // Reads "<name> { OFFSET ... CHANNELS ... (JOINT ... | End Site {...})* }" after ROOT/JOINT.
  void read_joint(Skeleton& skeleton, int parent, int depth) {
    const auto& name = next("a joint name");
    if (name.text == "{" || name.text == "}") fail(name.line, "missing joint name");
    if (depth > kMaxDepth) fail(name.line, fmt::format("joints nested deeper than {} levels", kMaxDepth));
    const int index = static_cast<int>(skeleton.joints.size());
    {
      Joint joint;
      joint.name = std::string(name.text);
      joint.parent = parent;
      skeleton.joints.push_back(std::move(joint));
    }
    expect("{");
    const auto off = offset();
    const auto& kw = next("CHANNELS");
    if (kw.text != "CHANNELS") fail(kw.line, fmt::format("expected CHANNELS, found '{}'", kw.text));
    const auto& count_token = next("a channel count");
    int count = -1;
    const auto [end, ec] = std::from_chars(count_token.text.data(), count_token.text.data() + count_token.text.size(), count);
    if (ec != std::errc() || end != count_token.text.data() + count_token.text.size() || count < 0 || count > 6)
      fail(count_token.line, fmt::format("bad channel count '{}' (0 to 6)", count_token.text));
    std::vector<Channel> channels;
    for (int i = 0; i < count; ++i) {
      const auto& t = next("a channel name");
      const auto c = parse_channel(t.text);
      if (!c) fail(t.line, fmt::format("unknown channel '{}'", t.text));
      if (std::find(channels.begin(), channels.end(), *c) != channels.end())
        fail(t.line, fmt::format("channel '{}' listed twice", t.text));
      channels.push_back(*c);
    }
    auto& joint = skeleton.joints[static_cast<std::size_t>(index)];
    joint.offset = off;
    joint.channels = std::move(channels);
    joint.first_channel = skeleton.channel_count;
    skeleton.channel_count += count;

    for (;;) {
      const auto& t = next("'}'");
      if (t.text == "}") return;
      if (t.text == "JOINT") {
        read_joint(skeleton, index, depth + 1);
      } else if (t.text == "End") {
        expect("Site");
        if (skeleton.joints[static_cast<std::size_t>(index)].end_site) fail(t.line, "a second End Site in one joint");
        expect("{");
        const auto site = offset();
        expect("}");
        skeleton.joints[static_cast<std::size_t>(index)].end_site = site;
      } else {
        fail(t.line, fmt::format("expected JOINT, End Site or '}}', found '{}'", t.text));
      }
    }
  }

  // ---- MOTION ---------------------------------------------------------------------------
  // The value after "<label>" on the line, e.g. "Frames: 994".
  std::string_view header_value(std::size_t& i, std::string_view label) {
    while (i < lines_.size() && trim(lines_[i]).empty()) ++i;
    if (i >= lines_.size()) fail(last_line(), fmt::format("truncated file: end of file while expecting '{}'", label));
    const auto line = trim(lines_[i]);
    if (line.substr(0, label.size()) != label)
      fail(static_cast<int>(i) + 1, fmt::format("expected '{}', found '{}'", label, line));
    return trim(line.substr(label.size()));
  }

  void read_motion(BvhFile& bvh) {
    auto& motion = bvh.motion;
    const int channels = bvh.skeleton.channel_count;
    motion.channel_count = channels;
    std::size_t i = motion_line_ + 1;
    if (trim(trim(lines_[motion_line_]).substr(6)).size() != 0)
      fail(static_cast<int>(motion_line_) + 1, "unexpected text after MOTION");

    const auto frames_text = header_value(i, "Frames:");
    const int frames_line = static_cast<int>(i) + 1;
    long frames = -1;
    const auto [fend, fec] = std::from_chars(frames_text.data(), frames_text.data() + frames_text.size(), frames);
    if (fec != std::errc() || fend != frames_text.data() + frames_text.size() || frames < 0 || frames > 100'000'000)
      fail(frames_line, fmt::format("bad frame count '{}'", frames_text));
    ++i;
    const auto time_text = header_value(i, "Frame Time:");
    motion.frame_time = parse_number(time_text, static_cast<int>(i) + 1);
    if (!(motion.frame_time > 0.0)) fail(static_cast<int>(i) + 1, "Frame Time must be positive");
    ++i;

    motion.frame_count = static_cast<int>(frames);
    // Frames comes from the file: reserve no more than the lines that follow can fill, so a
    // huge count in a short file is reported as a mismatch instead of exhausting memory.
    const auto possible = std::min(static_cast<std::size_t>(frames), lines_.size() - std::min(i, lines_.size()));
    motion.values.reserve(possible * static_cast<std::size_t>(channels));
    long seen = 0;
    for (; i < lines_.size(); ++i) {
      const auto line = trim(lines_[i]);
      if (line.empty()) continue;
      const int number = static_cast<int>(i) + 1;
      if (seen == frames)
        fail(number, fmt::format("frame count mismatch: Frames says {} but more motion lines follow", frames));
      int values = 0;
      std::size_t p = 0;
      while (p < line.size()) {
        while (p < line.size() && is_space(line[p])) ++p;
        if (p == line.size()) break;
        std::size_t q = p;
        while (q < line.size() && !is_space(line[q])) ++q;
        if (values == channels)
          fail(number, fmt::format("wrong number of values: more than the {} channels", channels));
        motion.values.push_back(parse_number(line.substr(p, q - p), number));
        ++values;
        p = q;
      }
      if (values != channels)
        fail(number, fmt::format("wrong number of values: {} instead of {} (truncated?)", values, channels));
      ++seen;
    }
    if (seen != frames)
      fail(last_line(), fmt::format("frame count mismatch: Frames says {} but the file has {} motion lines (truncated?)",
                                    frames, seen));
  }

  std::filesystem::path file_;
  std::vector<std::string_view> lines_;
  std::vector<Token> tokens_;
  std::size_t pos_ = 0;
  std::size_t motion_line_ = std::string_view::npos;
};

// Fixed decimals, without "-0.000" for values that round to zero.
void put_number(std::string& out, double v, int precision) {
  const auto start = out.size();
  fmt::format_to(std::back_inserter(out), "{:.{}f}", v, precision);
  if (out[start] == '-' && out.find_first_not_of("0.", start + 1) == std::string::npos) out.erase(start, 1);
}

void write_joint(std::string& out, const Skeleton& skeleton, int j, int depth, int precision) {
  const auto& joint = skeleton.joints[static_cast<std::size_t>(j)];
  const std::string indent(static_cast<std::size_t>(depth), '\t');
  out += indent + (joint.parent < 0 ? "ROOT " : "JOINT ") + joint.name + "\n" + indent + "{\n";
  auto offset = [&](const glm::dvec3& o, const std::string& in) {
    out += in + "\tOFFSET";
    for (int i = 0; i < 3; ++i) {
      out += ' ';
      put_number(out, o[i], precision);
    }
    out += '\n';
  };
  offset(joint.offset, indent);
  out += fmt::format("{}\tCHANNELS {}", indent, joint.channels.size());
  for (auto c : joint.channels) out += fmt::format(" {}", channel_name(c));
  out += '\n';
  for (int child : skeleton.children(j)) write_joint(out, skeleton, child, depth + 1, precision);
  if (joint.end_site) {
    out += indent + "\tEnd Site\n" + indent + "\t{\n";
    offset(*joint.end_site, indent + "\t");
    out += indent + "\t}\n";
  }
  out += indent + "}\n";
}

// write_bvh relies on file order being the depth-first order the hierarchy is written in.
void check_writable(const std::filesystem::path& path, const BvhFile& header, int frame_count, int precision) {
  const auto& s = header.skeleton;
  auto bad = [&](std::string_view why) { fail_at(path, 0, fmt::format("cannot write BVH: {}", why)); };
  if (precision < 0 || precision > 17) bad("precision must be 0 to 17");
  if (s.joints.empty() || s.joints[0].parent != -1) bad("the first joint must be the root");
  int channels = 0;
  for (std::size_t j = 0; j < s.joints.size(); ++j) {
    const auto& joint = s.joints[j];
    if (j > 0 && (joint.parent < 0 || joint.parent >= static_cast<int>(j))) bad("joints are not in hierarchy order");
    if (joint.first_channel != channels) bad("channel offsets are not consecutive");
    channels += static_cast<int>(joint.channels.size());
  }
  // Depth-first pre-order: each joint's parent is the previous joint or one of its ancestors.
  for (std::size_t j = 1; j < s.joints.size(); ++j) {
    int a = static_cast<int>(j) - 1;
    while (a >= 0 && a != s.joints[j].parent) a = s.joints[static_cast<std::size_t>(a)].parent;
    if (a < 0) bad("joints are not in depth-first order");
  }
  if (channels != s.channel_count || header.motion.channel_count != channels) bad("channel counts disagree");
  if (frame_count < 0) bad("negative frame count");
  if (!(header.motion.frame_time > 0.0) || !std::isfinite(header.motion.frame_time)) bad("frame time must be positive");
}

}  // namespace

BvhFile parse_bvh(std::string_view text, const std::filesystem::path& name_for_errors) {
  return Parser(text, name_for_errors).parse();
}

BvhFile read_bvh(const std::filesystem::path& path) { return parse_bvh(read_text_file(path, text_kind::kBvh), path); }

void write_bvh(const std::filesystem::path& path, const BvhFile& bvh, int precision) {
  const Motion& m = bvh.motion;
  if (m.frame_count < 0 || m.values.size() != static_cast<std::size_t>(m.frame_count) * static_cast<std::size_t>(m.channel_count))
    fail_at(path, 0, "cannot write BVH: motion values do not fill frame_count frames");
  write_bvh(path, bvh, m.frame_count, [&](int k, std::span<double> values) {
    const auto frame = m.frame(k);
    std::copy(frame.begin(), frame.end(), values.begin());
  }, precision);
}

void write_bvh(const std::filesystem::path& path, const BvhFile& header, int frame_count, const BvhFrameSource& next_frame,
               int precision) {
  check_writable(path, header, frame_count, precision);
  // Streamed a few frames at a time: a long motion's text (12.9 MB for 10,000 frames) is never
  // held whole in memory.
  std::string out = "HIERARCHY\n";
  write_joint(out, header.skeleton, 0, 0, precision);
  out += fmt::format("MOTION\nFrames: {}\nFrame Time: {}\n", frame_count, header.motion.frame_time);
  std::vector<double> frame(static_cast<std::size_t>(header.motion.channel_count));
  write_file_atomic(path, [&](std::ostream& os) {
    const auto put = [&] {
      os.write(out.data(), static_cast<std::streamsize>(out.size()));
      out.clear();
    };
    for (int k = 0; k < frame_count; ++k) {
      next_frame(k, frame);
      for (std::size_t c = 0; c < frame.size(); ++c) {
        if (!std::isfinite(frame[c])) fail_at(path, 0, "cannot write BVH: non-finite motion value");
        if (c) out += ' ';
        put_number(out, frame[c], precision);
      }
      out += '\n';
      if (out.size() >= (1 << 16)) put();
    }
    put();
  });
}

BvhFile select_frames(const BvhFile& bvh, int start, int last, int step, const std::filesystem::path& name_for_errors) {
  const int frames = bvh.motion.frame_count;
  if (step < 1) fail_at(name_for_errors, 0, fmt::format("frame step {} must be at least 1", step));
  if (start < 0 || last >= frames || start > last)
    fail_at(name_for_errors, 0,
            fmt::format("frame range {}..{} is empty or outside the motion's frames 0..{}", start, last, frames - 1));
  BvhFile out;
  out.skeleton = bvh.skeleton;
  out.motion.channel_count = bvh.motion.channel_count;
  out.motion.frame_time = bvh.motion.frame_time * step;
  for (int k = start; k <= last; k += step) {
    const auto f = bvh.motion.frame(k);
    out.motion.values.insert(out.motion.values.end(), f.begin(), f.end());
    ++out.motion.frame_count;
  }
  return out;
}

void scale_lengths(BvhFile& bvh, double factor) {
  if (!(factor > 0.0) || !std::isfinite(factor)) throw std::invalid_argument("scale_lengths: factor must be positive");
  auto& s = bvh.skeleton;
  for (auto& joint : s.joints) {
    joint.offset *= factor;
    if (joint.end_site) *joint.end_site *= factor;
    for (std::size_t i = 0; i < joint.channels.size(); ++i)
      if (!is_rotation(joint.channels[i]))
        for (int k = 0; k < bvh.motion.frame_count; ++k) bvh.motion.frame(k)[joint.first_channel + i] *= factor;
  }
  s.units.scale /= factor;
}

void change_axes(BvhFile& bvh, const glm::dmat3& q) {
  // Where each old axis goes: q · e_a = sign[a] · e_target[a].
  std::array<int, 3> target{};
  std::array<double, 3> sign{};
  for (int a = 0; a < 3; ++a) {
    int nonzero = 0;
    for (int b = 0; b < 3; ++b) {
      const double v = q[a][b];  // column a = image of e_a
      if (v == 1.0 || v == -1.0) {
        target[static_cast<std::size_t>(a)] = b;
        sign[static_cast<std::size_t>(a)] = v;
        ++nonzero;
      } else if (v != 0.0) {
        nonzero = 99;
      }
    }
    if (nonzero != 1) throw std::invalid_argument("change_axes: q must be a signed axis permutation");
  }
  if (glm::determinant(q) != 1.0) throw std::invalid_argument("change_axes: q must be a rotation (det +1)");
  auto& s = bvh.skeleton;
  for (auto& joint : s.joints) {
    joint.offset = q * joint.offset;
    if (joint.end_site) *joint.end_site = q * *joint.end_site;
    for (std::size_t i = 0; i < joint.channels.size(); ++i) {
      const int axis = static_cast<int>(joint.channels[i]) % 3;
      const int base = is_rotation(joint.channels[i]) ? 3 : 0;
      joint.channels[i] = static_cast<Channel>(base + target[static_cast<std::size_t>(axis)]);
      if (sign[static_cast<std::size_t>(axis)] < 0)
        for (int k = 0; k < bvh.motion.frame_count; ++k) {
          auto& v = bvh.motion.frame(k)[joint.first_channel + i];
          v = -v;
        }
    }
  }
  s.units.rotation = s.units.rotation * glm::transpose(q);
  s.auto_mapping = imported_auto_mapping(s, bvh.motion.values);   // its hinge axes are in file axes
}

}  // namespace hypotrack
