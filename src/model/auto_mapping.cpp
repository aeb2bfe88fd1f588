#include "hypotrack/model/auto_mapping.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <functional>
#include <glm/gtc/quaternion.hpp>
#include <optional>
#include <tuple>
#include <utility>

#include "hypotrack/model/body_model.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

constexpr std::size_t kMaxCandidates = 64;   // feet, hands or leaves paired up
// Thigh + shin + pelvis-to-head path of the figures the built-in sizes are for (cgspeed, 3dsMax):
// a part size in the built-in files times (this figure's length / kReferenceLength).
constexpr double kReferenceLength = 1.25;   // metres
constexpr double kZeroLength = 1e-3;         // metres: a bone shorter than this has no direction
constexpr double kBallMargin = 45.0;         // degrees beyond the observed range of a ball joint channel
constexpr double kBallHalfSpan = 90.0;       // degrees: a ball joint channel's limits span at least twice this
constexpr double kHingeMargin = 10.0;        // degrees beyond the observed range of a hinge
constexpr double kHingeLower = -10.0, kHingeUpper = 160.0;   // a hinge's limits include these (positive = flexion)
constexpr double kMinHingeMotion = 15.0;     // degrees a hinge must turn for its axis to be fitted
constexpr double kMinHingeShare = 0.6;       // and the share of the rotation about the fitted axis

enum class Side { None, Left, Right };

std::string lower(std::string_view s) {
  std::string out(s);
  for (auto& ch : out) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return out;
}

bool has(std::string_view name, std::initializer_list<std::string_view> keys) {
  const std::string n = lower(name);
  return std::any_of(keys.begin(), keys.end(), [&](std::string_view k) { return n.find(k) != std::string::npos; });
}

// Helper joints that lie along a limb without being one of its segments.
bool is_helper(std::string_view name) { return has(name, {"twist", "roll", "share"}); }

// Words of a joint name: split at punctuation and at case changes ("LHipJoint" → l, hip, joint;
// "CC_Base_L_Thigh" → cc, base, l, thigh; "lShldr" → l, shldr).
std::vector<std::string> words(std::string_view name) {
  std::vector<std::string> out;
  std::string cur;
  const auto up = [](char c) { return std::isupper(static_cast<unsigned char>(c)) != 0; };
  const auto low = [](char c) { return std::islower(static_cast<unsigned char>(c)) != 0; };
  for (std::size_t i = 0; i < name.size(); ++i) {
    const char c = name[i];
    if (!std::isalnum(static_cast<unsigned char>(c))) {
      if (!cur.empty()) out.push_back(lower(cur));
      cur.clear();
      continue;
    }
    const bool split = i > 0 && !cur.empty() &&
                       ((low(name[i - 1]) && up(c)) || (up(name[i - 1]) && up(c) && i + 1 < name.size() && low(name[i + 1])));
    if (split) {
      out.push_back(lower(cur));
      cur.clear();
    }
    cur += c;
  }
  if (!cur.empty()) out.push_back(lower(cur));
  return out;
}

Side name_side(std::string_view name) {
  for (const auto& w : words(name)) {
    if (w == "l" || w.starts_with("left")) return Side::Left;
    if (w == "r" || w.starts_with("right")) return Side::Right;
  }
  return Side::None;
}

std::string yaml_string(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

// `x` with at most `decimals` places, trailing zeros and a negative zero's sign left out.
std::string num(double x, int decimals = 3) {
  std::string t = fmt::format("{:.{}f}", x, decimals);
  if (t.find('.') != std::string::npos) t.erase(t.find_last_not_of('0') + 1);
  if (t.back() == '.') t.pop_back();
  return t == "-0" ? "0" : t;
}

std::string vec(const glm::dvec3& v, int decimals = 4) {
  return fmt::format("[{}, {}, {}]", num(v.x, decimals), num(v.y, decimals), num(v.z, decimals));
}

class Finder {
public:
  Finder(const Skeleton& s, std::span<const double> frames) : s_(s) {
    const auto n = static_cast<std::size_t>(s.channel_count);
    const std::size_t count = n == 0 ? 0 : frames.size() / n;
    if (count == 0) {
      rest_ = rest_frame(s);
      frames_.push_back(rest_);
    } else {
      for (std::size_t k = 0; k < count; ++k) frames_.push_back(frames.subspan(k * n, n));
    }
    world_.resize(s.joints.size());
    forward_kinematics(s, frames_.front(), world_);
    up_ = glm::transpose(s.units.rotation) * glm::dvec3(0.0, 1.0, 0.0);
    depth_.assign(s.joints.size(), 0);
    reach_.assign(s.joints.size(), 0.0);
    children_.resize(s.joints.size());
    for (std::size_t j = 0; j < s.joints.size(); ++j)
      if (s.joints[j].parent >= 0) {
        depth_[j] = depth_[static_cast<std::size_t>(s.joints[j].parent)] + 1;
        children_[static_cast<std::size_t>(s.joints[j].parent)].push_back(static_cast<int>(j));
      }
    for (std::size_t j = s.joints.size(); j-- > 0;) {
      const Joint& jt = s.joints[j];
      if (jt.end_site) reach_[j] = std::max(reach_[j], glm::length(*jt.end_site));
      if (jt.parent >= 0) {
        double& r = reach_[static_cast<std::size_t>(jt.parent)];
        r = std::max(r, glm::length(jt.offset) + reach_[j]);
      }
    }
  }

  Humanoid find() {
    Humanoid h;
    const auto [foot_a, foot_b, named_feet] = feet();
    const int legs_branch = lca(foot_a, foot_b);
    h.head = head(legs_branch, foot_a, foot_b);
    h.pelvis = lca(legs_branch, h.head);
    h.spine = path(h.pelvis, h.head);
    if (h.spine.size() < 3)
      fail(fmt::format("no spine joint between the hips joint '{}' and the head '{}'", name(h.pelvis), name(h.head)));
    h.torso = h.spine[1];
    h.neck = neck(h.spine);

    std::array<HumanoidLeg, 2> legs{leg(h.pelvis, foot_a, named_feet), leg(h.pelvis, foot_b, named_feet)};
    std::array<HumanoidArm, 2> arms = find_arms(h);
    const std::array<std::vector<int>, 2> leg_paths{path(h.pelvis, legs[0].ankle), path(h.pelvis, legs[1].ankle)};
    const std::array<std::vector<int>, 2> arm_paths{path(h.spine.front(), arms[0].hand), path(h.spine.front(), arms[1].hand)};

    // Sides: by the joint names when the two chains disagree, else by geometry at the reference
    // frame (the legs: which side of the forward direction the toes give; the arms: which side
    // of the hips' left–right axis), else file order.
    const int leg_order = by_names(leg_paths);
    bool swap_legs = leg_order < 0;
    if (leg_order == 0) {
      const glm::dvec3 forward = horizontal(toe_point(legs[0]) - pos(legs[0].ankle) + toe_point(legs[1]) - pos(legs[1].ankle));
      if (glm::length(forward) > 0.0) {
        const glm::dvec3 left = glm::cross(up_, glm::normalize(forward));
        swap_legs = glm::dot(pos(legs[0].thigh) - pos(legs[1].thigh), left) < 0.0;
      }
    }
    if (swap_legs) std::swap(legs[0], legs[1]);
    left_ = horizontal(pos(legs[0].thigh) - pos(legs[1].thigh));
    if (glm::length(left_) > 0.0) left_ = glm::normalize(left_);
    const int arm_order = by_names(arm_paths);
    if (arm_order < 0 || (arm_order == 0 && glm::dot(pos(arms[0].upper) - pos(arms[1].upper), left_) < 0.0))
      std::swap(arms[0], arms[1]);
    h.legs = legs;
    h.arms = arms;
    h.motion = motion_joint(h.pelvis);
    return h;
  }

  // Geometry for the mapping text.
  const Skeleton& skeleton() const { return s_; }
  std::span<const std::span<const double>> frames() const { return frames_; }
  glm::dvec3 pos(int j) const { return glm::dvec3(world_[static_cast<std::size_t>(j)][3]); }
  glm::dmat3 rot(int j) const { return glm::dmat3(world_[static_cast<std::size_t>(j)]); }
  glm::dvec3 up() const { return up_; }
  glm::dvec3 left() const { return left_; }
  const std::string& name(int j) const { return s_.joints.at(static_cast<std::size_t>(j)).name; }
  // The rest-pose vector from joint `a` down to its descendant `d`, file units (OFFSETs summed).
  glm::dvec3 chain(int a, int d) const {
    glm::dvec3 v(0.0);
    for (int j = d; j >= 0 && j != a; j = parent(j)) v += s_.joints[static_cast<std::size_t>(j)].offset;
    return v;
  }
  glm::dvec3 toe_point(const HumanoidLeg& leg) const {
    if (leg.toe >= 0) return pos(leg.toe);
    const auto& site = s_.joints[static_cast<std::size_t>(leg.ankle)].end_site;
    return site ? glm::dvec3(world_[static_cast<std::size_t>(leg.ankle)] * glm::dvec4(*site, 1.0)) : pos(leg.ankle);
  }
  std::vector<int> path(int ancestor, int descendant) const {
    std::vector<int> p;
    for (int j = descendant; j != ancestor; j = parent(j)) {
      if (j < 0) return {};
      p.push_back(j);
    }
    p.push_back(ancestor);
    std::reverse(p.begin(), p.end());
    return p;
  }

private:
  [[noreturn]] static void fail(const std::string& what) {
    throw Error("automatic body mapping: " + what + " (give a mapping file, docs/body_model.md)");
  }
  int parent(int j) const { return s_.joints[static_cast<std::size_t>(j)].parent; }
  double metres(const glm::dvec3& file) const { return s_.units.scale * glm::length(file); }
  glm::dvec3 horizontal(const glm::dvec3& v) const { return v - glm::dot(v, up_) * up_; }
  bool is_ancestor(int a, int d) const {
    for (int j = d; j >= 0; j = parent(j))
      if (j == a) return true;
    return false;
  }
  int lca(int a, int b) const {
    while (depth_[static_cast<std::size_t>(a)] > depth_[static_cast<std::size_t>(b)]) a = parent(a);
    while (depth_[static_cast<std::size_t>(b)] > depth_[static_cast<std::size_t>(a)]) b = parent(b);
    while (a != b) a = parent(a), b = parent(b);
    return a;
  }
  const std::vector<int>& kids(int j) const { return children_[static_cast<std::size_t>(j)]; }
  double height(int j) const { return glm::dot(pos(j), up_); }

  // Named joints no ancestor of which has such a name (LeftFoot, not LeftFootEnd below it).
  std::vector<int> named(const std::function<bool(std::string_view)>& match) const {
    std::vector<int> out;
    std::vector<char> matched(s_.joints.size(), 0), below(s_.joints.size(), 0);   // parents come first
    for (std::size_t j = 0; j < s_.joints.size(); ++j) {
      const int p = s_.joints[j].parent;
      below[j] = p >= 0 && (matched[static_cast<std::size_t>(p)] || below[static_cast<std::size_t>(p)]);
      matched[j] = match(s_.joints[j].name);
      if (matched[j] && !below[j]) out.push_back(static_cast<int>(j));
    }
    return out;
  }

  // The best pair of candidates on separate branches: opposite name sides first, then `score`
  // (lower wins); among the kMaxCandidates best scores, so that a skeleton of thousands of
  // look-alike joints costs no more.
  template <class Score>
  std::optional<std::pair<int, int>> pair_of(std::vector<int> c, Score score) const {
    std::stable_sort(c.begin(), c.end(), [&](int x, int y) { return score(x) < score(y); });
    if (c.size() > kMaxCandidates) c.resize(kMaxCandidates);
    std::optional<std::pair<int, int>> best;
    double best_score = INFINITY;
    for (std::size_t i = 0; i < c.size(); ++i)
      for (std::size_t k = i + 1; k < c.size(); ++k) {
        if (is_ancestor(c[i], c[k]) || is_ancestor(c[k], c[i])) continue;
        const Side a = name_side(name(c[i])), b = name_side(name(c[k]));
        const bool opposite = a != Side::None && b != Side::None && a != b;
        const double sc = (opposite ? 0.0 : 1e9) + score(c[i]) + score(c[k]);
        if (sc < best_score) {
          best_score = sc;
          best = std::pair{c[i], c[k]};
        }
      }
    return best;
  }

  // Two feet: joints named foot or ankle; else the two lowest leaf joints at the reference frame.
  std::tuple<int, int, bool> feet() const {
    const auto low = [&](int j) { return height(j); };
    if (const auto p = pair_of(named([](std::string_view n) { return has(n, {"foot", "ankle"}) && !has(n, {"toe"}) && !is_helper(n); }), low))
      return {p->first, p->second, true};
    std::vector<int> leaves;
    for (std::size_t j = 0; j < s_.joints.size(); ++j)
      if (kids(static_cast<int>(j)).empty()) leaves.push_back(static_cast<int>(j));
    std::stable_sort(leaves.begin(), leaves.end(), [&](int a, int b) { return height(a) < height(b); });
    if (leaves.size() > kMaxCandidates) leaves.resize(kMaxCandidates);
    // Each of the two chains below the joint where they part needs a thigh, knee and ankle.
    const auto long_enough = [&](int leaf, int top) { return depth_[static_cast<std::size_t>(leaf)] - depth_[static_cast<std::size_t>(top)] >= 3; };
    for (std::size_t a = 0; a < leaves.size(); ++a)
      for (std::size_t k = a + 1; k < leaves.size(); ++k) {
        const int top = lca(leaves[a], leaves[k]);
        if (long_enough(leaves[a], top) && long_enough(leaves[k], top)) return {leaves[a], leaves[k], false};
      }
    fail("no two leg chains: no two joints named foot or ankle on separate branches, nor two leaf chains");
  }

  // Off the legs: the joint's branch leaves the leg chains at or above the joint where they part.
  bool off_legs(int j, int branch, int a, int b) const {
    if (is_ancestor(j, branch)) return false;
    return !is_ancestor(branch, j) || (lca(j, a) == branch && lca(j, b) == branch && j != branch);
  }

  int head(int branch, int a, int b) const {
    std::vector<int> c;
    for (int j : named([](std::string_view n) { return has(n, {"head"}); }))
      if (off_legs(j, branch, a, b)) c.push_back(j);
    if (!c.empty()) return *std::min_element(c.begin(), c.end(), [&](int x, int y) { return depth_[static_cast<std::size_t>(x)] < depth_[static_cast<std::size_t>(y)]; });
    int best = -1;
    for (std::size_t j = 0; j < s_.joints.size(); ++j)
      if (kids(static_cast<int>(j)).empty() && off_legs(static_cast<int>(j), branch, a, b) &&
          (best < 0 || height(static_cast<int>(j)) > height(best)))
        best = static_cast<int>(j);
    if (best < 0) fail(fmt::format("no head: no joint named head and no chain above the legs' joint '{}'", name(branch)));
    return best;
  }

  // The first spine joint named neck that does not sit on its parent (CMU's Neck1, not Neck), else the head's parent.
  int neck(const std::vector<int>& spine) const {
    for (std::size_t i = 1; i + 1 < spine.size(); ++i)
      if (has(name(spine[i]), {"neck"}) && metres(s_.joints[static_cast<std::size_t>(spine[i])].offset) > kZeroLength)
        return spine[i];
    return spine[spine.size() - 2];
  }

  // The nearest ancestor of j that is not a twist/roll helper, stopping at `stop` (returns -1 there).
  int segment_above(int j, int stop) const {
    for (int a = parent(j); a >= 0 && a != stop; a = parent(a))
      if (!is_helper(name(a))) return a;
    return -1;
  }

  // The child of j on its longest chain.
  int main_child(int j) const {
    int best = -1;
    double best_reach = -1.0;
    for (int c : kids(j)) {
      const double r = glm::length(s_.joints[static_cast<std::size_t>(c)].offset) + reach_[static_cast<std::size_t>(c)];
      if (r > best_reach) best = c, best_reach = r;
    }
    return best;
  }

  // The three consecutive joints below `top` on `chain` (top … leaf) with the two longest bones
  // between them (thigh–knee–ankle, upper arm–forearm–hand) when the names do not tell.
  std::array<int, 3> by_lengths(const std::vector<int>& c) const {
    std::array<int, 3> best{-1, -1, -1};
    double best_sum = -1.0;
    for (std::size_t i = 1; i + 2 < c.size(); ++i) {
      const double sum = metres(chain(c[i], c[i + 1])) + metres(chain(c[i + 1], c[i + 2]));
      if (sum > best_sum) best_sum = sum, best = {c[i], c[i + 1], c[i + 2]};
    }
    return best;
  }

  std::vector<int> down_from(int j) const {
    std::vector<int> out{j};
    for (int c = main_child(j); c >= 0; c = main_child(c)) out.push_back(c);
    return out;
  }

  HumanoidLeg leg(int pelvis, int foot, bool named_foot) const {
    HumanoidLeg leg;
    if (named_foot) {
      leg.ankle = foot;
      leg.knee = segment_above(foot, pelvis);
      leg.thigh = leg.knee < 0 ? -1 : segment_above(leg.knee, pelvis);
    } else {
      const auto [t, k, a] = by_lengths(path(pelvis, foot));
      leg = {t, k, a, -1};
    }
    if (leg.thigh < 0)
      fail(fmt::format("the leg chain from the hips joint '{}' to '{}' has no thigh and knee joints", name(pelvis), name(foot)));
    leg.toe = target(leg.ankle, false);
    return leg;
  }

  // Two hands branching off the spine above the pelvis: joints named hand or wrist, else the two
  // longest side chains of the spine.
  std::array<HumanoidArm, 2> find_arms(const Humanoid& h) const {
    const auto branch_of = [&](int j) { return lca(j, h.head); };   // where j's chain leaves the spine
    const auto on_upper_spine = [&](int j) {
      const int b = branch_of(j);
      return b != j && b != h.pelvis && std::find(h.spine.begin(), h.spine.end(), b) != h.spine.end();
    };
    std::vector<int> c;
    for (int j : named([](std::string_view n) {
           return has(n, {"hand", "wrist"}) && !has(n, {"finger", "thumb", "index", "middle", "ring", "pinky"}) && !is_helper(n);
         }))
      if (on_upper_spine(j)) c.push_back(j);
    std::array<HumanoidArm, 2> arms;
    const auto shallow = [&](int j) { return static_cast<double>(depth_[static_cast<std::size_t>(j)]); };
    if (const auto p = pair_of(c, shallow)) {
      for (int i = 0; i < 2; ++i) {
        const int hand = i == 0 ? p->first : p->second;
        HumanoidArm& a = arms[static_cast<std::size_t>(i)];
        a.hand = hand;
        a.fore = segment_above(hand, branch_of(hand));
        a.upper = a.fore < 0 ? -1 : segment_above(a.fore, branch_of(hand));
        if (a.upper < 0)
          fail(fmt::format("the arm chain from the spine joint '{}' to '{}' has no upper arm and forearm joints",
                           name(branch_of(hand)), name(hand)));
      }
    } else {
      std::vector<int> roots;   // side chains of the spine above the pelvis, longest first
      for (std::size_t i = 1; i < h.spine.size(); ++i)
        for (int ch : kids(h.spine[i]))
          if (std::find(h.spine.begin(), h.spine.end(), ch) == h.spine.end()) roots.push_back(ch);
      std::sort(roots.begin(), roots.end(), [&](int x, int y) { return reach_[static_cast<std::size_t>(x)] > reach_[static_cast<std::size_t>(y)]; });
      for (std::size_t i = 0; i < 2; ++i) {
        std::array<int, 3> found{-1, -1, -1};
        if (i < roots.size()) {
          std::vector<int> side_chain{parent(roots[i])};
          for (int j : down_from(roots[i])) side_chain.push_back(j);
          found = by_lengths(side_chain);
        }
        if (found[2] < 0)
          fail(fmt::format("no two arm chains branch from the spine between the hips joint '{}' and the head '{}'",
                           name(h.pelvis), name(h.head)));
        arms[i].upper = found[0], arms[i].fore = found[1], arms[i].hand = found[2];
      }
    }
    for (auto& a : arms) {
      const int first = path(branch_of(a.hand), a.hand).at(1);
      a.clavicle = first == a.upper ? -1 : first;
      a.hand_to = target(a.hand, true);
    }
    return arms;
  }

  // What a hand or foot points at: a joint down its longest chain (a hand's middle finger first),
  // past joints at its own place (CMU's LeftFingerBase); -1 for its End Site or nothing.
  int target(int j, bool hand) const {
    int c = -1;
    if (hand)
      for (int ch : kids(j))
        if (has(name(ch), {"mid"})) c = ch;
    if (c < 0) c = main_child(j);
    while (c >= 0 && metres(chain(j, c)) <= kZeroLength) c = main_child(c);
    return c;
  }

  // Which of two chains the names make the left one: 1 the first, -1 the second, 0 open.
  int by_names(const std::array<std::vector<int>, 2>& chains) const {
    std::array<int, 2> vote{};
    for (int i = 0; i < 2; ++i)
      for (std::size_t k = 1; k < chains[static_cast<std::size_t>(i)].size(); ++k) {
        const Side sd = name_side(name(chains[static_cast<std::size_t>(i)][k]));
        vote[static_cast<std::size_t>(i)] += sd == Side::Left ? 1 : sd == Side::Right ? -1 : 0;
      }
    if (vote[0] > 0 && vote[1] < 0) return 1;
    if (vote[0] < 0 && vote[1] > 0) return -1;
    return 0;
  }

  // The joint at or above the pelvis with 3 position and 3 rotation channels whose positions vary
  // most over the frames; the nearest the pelvis when none varies (Bandai's static joint_Root
  // above its Hips).
  int motion_joint(int pelvis) const {
    int best = -1;
    double best_spread = -1.0;
    for (int j = pelvis; j >= 0; j = parent(j)) {
      const Joint& jt = s_.joints[static_cast<std::size_t>(j)];
      const auto positions = std::count_if(jt.channels.begin(), jt.channels.end(), [](Channel c) { return !is_rotation(c); });
      if (positions != 3 || jt.channels.size() - static_cast<std::size_t>(positions) != 3) continue;
      double spread = 0.0;
      for (std::size_t c = 0; c < jt.channels.size(); ++c) {
        if (is_rotation(jt.channels[c])) continue;
        double lo = INFINITY, hi = -INFINITY;
        for (const auto& f : frames_) {
          const double v = f[static_cast<std::size_t>(jt.first_channel) + c];
          lo = std::min(lo, v), hi = std::max(hi, v);
        }
        spread += hi - lo;
      }
      if (spread > best_spread + 1e-9) best = j, best_spread = spread;
    }
    return best;
  }

  const Skeleton& s_;
  std::vector<double> rest_;
  std::vector<std::span<const double>> frames_;
  std::vector<glm::dmat4> world_;   // reference frame, file units and axes
  glm::dvec3 up_{0.0, 1.0, 0.0};    // file axes
  glm::dvec3 left_{1.0, 0.0, 0.0};  // file axes, horizontal
  std::vector<int> depth_;
  std::vector<std::vector<int>> children_;
  std::vector<double> reach_;       // longest chain below each joint, file units
};

// The rotation of a joint's own rotation channels in one frame (file axes), as local_transform composes them.
glm::dquat joint_rotation(const Joint& jt, std::span<const double> frame) {
  glm::dquat q(1.0, 0.0, 0.0, 0.0);
  for (std::size_t c = 0; c < jt.channels.size(); ++c)
    if (is_rotation(jt.channels[c])) {
      glm::dvec3 axis(0.0);
      axis[static_cast<int>(jt.channels[c]) % 3] = 1.0;
      q = q * glm::angleAxis(glm::radians(frame[static_cast<std::size_t>(jt.first_channel) + c]), axis);
    }
  return q;
}

// The rotation vector (axis · radians, angle in [0, π]) of a unit quaternion.
glm::dvec3 rotation_vector(glm::dquat q) {
  if (q.w < 0.0) q = -q;
  const glm::dvec3 v(q.x, q.y, q.z);
  const double s = glm::length(v);
  return s < 1e-12 ? glm::dvec3(0.0) : v * (2.0 * std::atan2(s, q.w) / s);
}

// Twist (degrees, (-180, 180]) of q about the unit axis a, as PoseSpace reads a hinge.
double twist_degrees(const glm::dquat& q, const glm::dvec3& a) {
  double angle = 2.0 * std::atan2(glm::dot(glm::dvec3(q.x, q.y, q.z), a), q.w);
  if (angle > glm::pi<double>()) angle -= 2.0 * glm::pi<double>();
  if (angle <= -glm::pi<double>()) angle += 2.0 * glm::pi<double>();
  return glm::degrees(angle);
}

// The dominant eigenvector of a symmetric positive semi-definite matrix, and its share of the trace.
std::pair<glm::dvec3, double> principal_axis(const glm::dmat3& m) {
  glm::dvec3 v(1.0, 0.7, 0.4);
  for (int i = 0; i < 100; ++i) {
    const glm::dvec3 w = m * v;
    if (glm::length(w) < 1e-300) return {glm::dvec3(1.0, 0.0, 0.0), 0.0};
    v = glm::normalize(w);
  }
  const double trace = m[0][0] + m[1][1] + m[2][2];
  return {v, trace > 0.0 ? glm::dot(v, m * v) / trace : 0.0};
}

class Writer {
public:
  Writer(const Finder& f, const Humanoid& h) : f_(f), h_(h), s_(f.skeleton()) {
    const auto& legs = h.legs;
    double leg = 0.0;
    for (const auto& l : legs) leg += metres(f.chain(l.thigh, l.knee)) + metres(f.chain(l.knee, l.ankle));
    double spine = 0.0;
    for (std::size_t i = 1; i < h.spine.size(); ++i) spine += metres(s_.joints[static_cast<std::size_t>(h.spine[i])].offset);
    k_ = (leg / 2.0 + spine) / kReferenceLength;
  }

  std::string text() const {
    std::string t;
    t += fmt::format(
        "# hypotrack body mapping (format: docs/body_model.md), derived automatically from the skeleton\n"
        "# with root '{}': joints found by topology and names, sizes those of data/body/cgspeed.yaml\n"
        "# times {:.3f} (this figure's leg and spine length over 1.25 m), hinge axes and limits from the\n"
        "# file's motion. Save it (hypotrack body FILE.bvh --print-mapping), edit it, pass it with --mapping.\n",
        s_.joints.front().name, k_);
    t += fmt::format("family: {}\ngrid: {{l_divisions: 4, theta_divisions: 8}}\nparts:\n", kAutoFamily);
    const auto& L = h_.legs;
    const auto& A = h_.arms;
    const glm::dvec3 hips_lateral = f_.pos(L[0].thigh) - f_.pos(L[1].thigh);
    const glm::dvec3 arms_lateral = f_.pos(A[0].upper) - f_.pos(A[1].upper);
    // The pelvis starts below the hip joints' level along its axis, as the built-in ones do.
    const int pelvis_to = first_away(h_.spine);
    const glm::dvec3 pelvis_dir = glm::normalize(f_.chain(h_.pelvis, pelvis_to));
    const double hips_along = 0.5 * s_.units.scale *
                              (glm::dot(f_.chain(h_.pelvis, L[0].thigh), pelvis_dir) + glm::dot(f_.chain(h_.pelvis, L[1].thigh), pelvis_dir));
    t += part("pelvis", h_.pelvis, joint_to(pelvis_to), "cone", radii(0.16, 0.11), "", length(0.2),
              x_axis(h_.pelvis, hips_lateral, pelvis_dir), offset(hips_along - 0.06 * k_));
    const int torso_to = h_.neck == h_.torso ? h_.head : h_.neck;
    t += part("torso", h_.torso, joint_to(torso_to), "cone", radii(0.15, 0.10), ", taper: 1.1", "auto",
              x_axis(h_.torso, arms_lateral, glm::normalize(f_.chain(h_.torso, torso_to))), "");
    const auto& head = s_.joints[static_cast<std::size_t>(h_.head)];
    // The head points at its End Site, else up at the reference frame (in its own axes).
    const glm::dvec3 head_dir = head.end_site && metres(*head.end_site) > kZeroLength
                                    ? glm::normalize(*head.end_site)
                                    : glm::normalize(glm::transpose(f_.rot(h_.head)) * f_.up());
    t += part("head", h_.head, head.end_site && metres(*head.end_site) > kZeroLength ? "end_site" : vec(head_dir), "ellipsoid",
              radii(0.075, 0.095), "", length(0.23), x_axis(h_.head, arms_lateral, head_dir), offset(-0.02 * k_),
              ", grid: {l_divisions: 2}");
    for (int i = 0; i < 2; ++i)
      t += part(side(i) + "_upper_arm", A[i].upper, joint_to(A[i].fore), "cone", radius(0.05), ", taper: 0.8", "", "", "");
    for (int i = 0; i < 2; ++i)
      t += part(side(i) + "_lower_arm", A[i].fore, joint_to(A[i].hand), "cone", radius(0.04), ", taper: 0.75", "", "", "");
    for (int i = 0; i < 2; ++i)
      t += part(side(i) + "_hand", A[i].hand, pointing(A[i].hand, A[i].hand_to).first, "ellipsoid", radii(0.025, 0.045), "",
                length(0.18), "", "", ", grid: {l_divisions: 2, theta_divisions: 4}");
    for (int i = 0; i < 2; ++i)
      t += part(side(i) + "_upper_leg", L[i].thigh, joint_to(L[i].knee), "cone", radius(0.08), ", taper: 0.65", "", "", "");
    for (int i = 0; i < 2; ++i)
      t += part(side(i) + "_lower_leg", L[i].knee, joint_to(L[i].ankle), "cone", radius(0.055), ", taper: 0.7", "", "", "");
    for (int i = 0; i < 2; ++i) {
      const auto [to, toe] = pointing(L[i].ankle, L[i].toe);
      t += part(side(i) + "_foot", L[i].ankle, to, "box", radii(0.045, 0.035), "", length(0.25),
                x_axis(L[i].ankle, hips_lateral, glm::normalize(toe)), offset(-0.05 * k_), ", grid: {l_divisions: 2}");
    }
    t += "# HumanEva markers default to the parts' joints; the neck is the neck joint itself.\n";
    t += fmt::format("markers:\n  neck: {{joint: {}}}\n", yaml_string(f_.name(h_.neck)));
    t += roberts22();
    return t;
  }

private:
  double metres(const glm::dvec3& v) const { return s_.units.scale * glm::length(v); }
  static std::string side(int i) { return i == 0 ? "left" : "right"; }
  std::string joint_to(int j) const { return yaml_string(f_.name(j)); }
  std::string radii(double x, double y) const { return fmt::format("[{}, {}]", num(x * k_), num(y * k_)); }
  std::string radius(double r) const { return num(r * k_); }
  std::string length(double l) const { return num(l * k_); }
  static std::string offset(double z) { return fmt::format(", offset: [0, 0, {}]", num(z)); }

  // A hand's or foot's `to` and direction: the target joint, else its End Site, else on along
  // the bone that ends at it.
  std::pair<std::string, glm::dvec3> pointing(int j, int target) const {
    if (target >= 0) return {joint_to(target), f_.chain(j, target)};
    const Joint& jt = s_.joints[static_cast<std::size_t>(j)];
    if (jt.end_site && metres(*jt.end_site) > kZeroLength) return {"end_site", *jt.end_site};
    return {vec(glm::normalize(jt.offset)), jt.offset};
  }

  // The first spine joint after the pelvis that is away from it (CMU's LowerBack sits on the Hips).
  int first_away(const std::vector<int>& spine) const {
    for (std::size_t i = 1; i < spine.size(); ++i)
      if (metres(f_.chain(spine.front(), spine[i])) > kZeroLength) return spine[i];
    return spine.back();
  }

  // `lateral` (file axes, reference frame) in joint j's own axes, when it is not along the bone.
  std::string x_axis(int j, const glm::dvec3& lateral, const glm::dvec3& bone) const {
    if (!(glm::length(lateral) > 0.0)) return "";
    const glm::dvec3 local = glm::normalize(glm::transpose(f_.rot(j)) * lateral);
    if (std::abs(glm::dot(local, bone)) > 0.9) return "";
    return ", x_axis: " + vec(local);
  }

  std::string part(const std::string& name, int bone, const std::string& to, const std::string& kind, const std::string& r,
                   const std::string& taper, const std::string& len, const std::string& x, const std::string& off,
                   const std::string& grid = "") const {
    return fmt::format("  - {{name: {}, bone: {}, to: {}, kind: {}, radius0: {}{}{}{}{}{}}}\n", name, yaml_string(f_.name(bone)), to,
                       kind, r, taper, len.empty() ? "" : ", length: " + len, x, off, grid);
  }

  // Unwrapped values of one channel over the frames (no ±360 jumps).
  std::vector<double> series(int channel) const {
    std::vector<double> out;
    for (const auto& fr : f_.frames()) {
      double v = fr[static_cast<std::size_t>(channel)];
      if (!out.empty()) v -= 360.0 * std::round((v - out.back()) / 360.0);
      out.push_back(v);
    }
    return out;
  }

  // The observed range widened by kBallMargin, at least ±kBallHalfSpan about its middle, at most a turn.
  static std::pair<double, double> ball_limits(const std::vector<double>& v) {
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    const double mid = 0.5 * (*lo + *hi);
    double lower = std::min(*lo - kBallMargin, mid - kBallHalfSpan), upper = std::max(*hi + kBallMargin, mid + kBallHalfSpan);
    if (upper - lower > 360.0) lower = mid - 180.0, upper = mid + 180.0;
    return {std::floor(lower), std::ceil(upper)};
  }

  std::string rotations(int j, bool limits) const {
    const Joint& jt = s_.joints[static_cast<std::size_t>(j)];
    std::string t;
    for (std::size_t c = 0; c < jt.channels.size(); ++c) {
      if (!is_rotation(jt.channels[c])) continue;
      t += fmt::format("  - {{joint: {}, channel: {}", yaml_string(jt.name), channel_name(jt.channels[c]));
      if (limits) {
        const auto [lo, hi] = ball_limits(series(jt.first_channel + static_cast<int>(c)));
        t += fmt::format(", limits: [{}, {}]", lo, hi);
      }
      t += "}\n";
    }
    return t;
  }

  // The hinge of an elbow or knee: the principal axis of the joint's rotation over the frames,
  // else the axis normal to the bone and the body's forward direction; signed so that positive
  // is flexion: at the reference frame the distal end moves towards the proximal joint (a bent
  // limb), else forward for an elbow and backward for a knee (a straight one), else the way the
  // motion turns it most.
  std::string hinge(int proximal, int j, int distal, bool knee) const {
    const Joint& jt = s_.joints[static_cast<std::size_t>(j)];
    std::vector<glm::dquat> q;
    glm::dmat3 scatter(0.0);
    double largest = 0.0;
    for (const auto& fr : f_.frames()) {
      q.push_back(joint_rotation(jt, fr));
      const glm::dvec3 w = rotation_vector(q.back());
      scatter += glm::outerProduct(w, w);
      largest = std::max(largest, glm::degrees(glm::length(w)));
    }
    const glm::dvec3 bone = glm::normalize(f_.chain(j, distal));
    const glm::dvec3 forward = glm::transpose(f_.rot(j)) * glm::cross(f_.left(), f_.up());
    auto [axis, share] = principal_axis(scatter);
    if (largest < kMinHingeMotion || share < kMinHingeShare || q.size() < 2) {
      const glm::dvec3 n = glm::cross(bone, forward);
      axis = glm::length(n) > 1e-6 ? glm::normalize(n) : glm::dvec3(1.0, 0.0, 0.0);
    }
    // A positive turn moves the distal end along axis × bone.
    const glm::dvec3 move = glm::cross(axis, bone);
    const double closing = glm::dot(move, glm::normalize(glm::transpose(f_.rot(j)) * (f_.pos(proximal) - f_.pos(j))));
    const double towards = glm::dot(move, forward);
    if (std::abs(closing) > 0.2) {
      if (closing < 0.0) axis = -axis;
    } else if (std::abs(towards) > 0.2) {
      if ((towards < 0.0) != knee) axis = -axis;
    } else {
      double sum = 0.0;   // flexion is the side the motion spends its time on
      for (const auto& r : q) sum += twist_degrees(r, axis);
      if (sum < 0.0) axis = -axis;
    }
    double lo = kHingeLower, hi = kHingeUpper;
    for (const auto& r : q) {
      const double a = twist_degrees(r, axis);
      lo = std::min(lo, a - kHingeMargin), hi = std::max(hi, a + kHingeMargin);
    }
    return fmt::format("  - {{joint: {}, hinge: {}, limits: [{}, {}]}}\n", yaml_string(jt.name), vec(axis, 6), std::floor(lo), std::ceil(hi));
  }

  static int rotation_count(const Joint& jt) {
    return static_cast<int>(std::count_if(jt.channels.begin(), jt.channels.end(), [](Channel c) { return is_rotation(c); }));
  }

  // Roberts' 22 DOFs, or nothing when a joint lacks the channels they need.
  std::string roberts22() const {
    if (h_.motion < 0) return "";
    for (int j : {h_.arms[0].upper, h_.arms[0].fore, h_.arms[1].upper, h_.arms[1].fore, h_.legs[0].thigh, h_.legs[0].knee,
                  h_.legs[1].thigh, h_.legs[1].knee})
      if (rotation_count(s_.joints[static_cast<std::size_t>(j)]) != 3) return "";
    std::string t =
        "# Roberts' 22 DOFs: the translation and orientation of the joint that carries the motion, 3 per\n"
        "# shoulder and hip, elbow and knee hinges (positive = flexion); limits in degrees from the motion.\n"
        "roberts22:\n";
    const Joint& m = s_.joints[static_cast<std::size_t>(h_.motion)];
    for (Channel c : m.channels)
      if (!is_rotation(c)) t += fmt::format("  - {{joint: {}, channel: {}}}\n", yaml_string(m.name), channel_name(c));
    t += rotations(h_.motion, false);
    for (const auto& a : h_.arms) t += rotations(a.upper, true) + hinge(a.upper, a.fore, a.hand, false);
    for (const auto& l : h_.legs) t += rotations(l.thigh, true) + hinge(l.thigh, l.knee, l.ankle, true);
    return t;
  }

  const Finder& f_;
  const Humanoid& h_;
  const Skeleton& s_;
  double k_ = 1.0;   // size factor
};

}  // namespace

Humanoid find_humanoid(const Skeleton& skeleton, std::span<const double> frames) {
  if (skeleton.joints.empty()) throw Error("automatic body mapping: the skeleton has no joints");
  return Finder(skeleton, frames).find();
}

std::string auto_body_mapping(const Skeleton& skeleton, std::span<const double> frames) {
  if (skeleton.joints.empty()) throw Error("automatic body mapping: the skeleton has no joints");
  Finder finder(skeleton, frames);
  const Humanoid h = finder.find();
  return Writer(finder, h).text();
}

std::string imported_auto_mapping(const Skeleton& skeleton, std::span<const double> frames) {
  if (detect_skeleton_family(skeleton) != kAutoFamily) return "";
  try {
    return auto_body_mapping(skeleton, frames);
  } catch (const Error&) {
    return "";   // not humanoid: build_body_model says why when a body is asked for
  }
}

}  // namespace hypotrack
