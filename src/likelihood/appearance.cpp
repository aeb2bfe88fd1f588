#include "hypotrack/likelihood/appearance.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <numeric>
#include <sstream>
#include <yaml-cpp/yaml.h>

#include "hypotrack/likelihood/similarity.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/paths.hpp"
#include "hypotrack/util/text_file.hpp"
#include "util/yaml_key.hpp"

namespace hypotrack {
namespace {

std::string_view part_class(std::string_view name) {
  for (std::string_view side : {"left_", "right_"})
    if (name.substr(0, side.size()) == side) return name.substr(side.size());
  return name;
}

// Neighbouring atomic regions of one part: θ ± 1 (wrapping) or l ± 1 on the side, a cap and
// the ring of side cells next to it.
bool adjacent_regions(const Part& part, int a, int b) {
  const int L = part.grid.l_divisions, T = part.grid.theta_divisions, side = L * T;
  if (a > b) std::swap(a, b);
  if (b >= side) {   // b is a cap: z = 0 touches ring l = 0, z = length ring l = L − 1
    if (a >= side) return false;
    return (b == side && a / T == 0) || (b == side + 1 && a / T == L - 1);
  }
  const int la = a / T, ta = a % T, lb = b / T, tb = b % T;
  if (la == lb) return (ta - tb + T) % T == 1 || (tb - ta + T) % T == 1;
  return ta == tb && std::abs(la - lb) == 1;
}

void normalise(std::span<const std::uint32_t> counts, std::span<float> out) {
  const double n = std::accumulate(counts.begin(), counts.end(), 0.0);
  for (std::size_t i = 0; i < counts.size(); ++i) out[i] = n > 0.0 ? static_cast<float>(counts[i] / n) : 0.0f;
}

}  // namespace

double ClothingPrior::operator()(const BodyModel& body, int a, int b) const {
  int pa = 0, pb = 0;
  while (pa + 1 < static_cast<int>(body.parts.size()) && body.region_base(pa + 1) <= a) ++pa;
  while (pb + 1 < static_cast<int>(body.parts.size()) && body.region_base(pb + 1) <= b) ++pb;
  if (pa == pb)
    return adjacent_regions(body.parts[pa], a - body.region_base(pa), b - body.region_base(pb)) ? same_part_adjacent
                                                                                                 : same_part;
  const std::string_view ca = part_class(body.parts[pa].name), cb = part_class(body.parts[pb].name);
  for (const Pair& pair : pairs)
    if ((pair.a == ca && pair.b == cb) || (pair.a == cb && pair.b == ca)) return pair.prior;
  return other;
}

ClothingPrior load_clothing_prior(const std::filesystem::path& yaml) {
  const YAML::Node root = load_yaml(read_text_file(yaml, text_kind::kClothingPrior), yaml);
  if (!root.IsMap()) fail_at(yaml, 0, "expected a map (same_part_adjacent, same_part, other, pairs)");
  const auto prior = [&](const YAML::Node& node, const std::string& key) {
    double v = 0.0;
    if (!node.IsScalar() || !YAML::convert<double>::decode(node, v) || !(v > 0.0 && v <= 1.0))
      fail_at(yaml, node.Mark().line + 1, fmt::format("'{}' must be a prior in (0, 1]", key));
    return v;
  };
  ClothingPrior out;
  for (const auto& item : root) {
    const std::string key = yaml_key(item.first, yaml);
    if (key == "same_part_adjacent") out.same_part_adjacent = prior(item.second, key);
    else if (key == "same_part") out.same_part = prior(item.second, key);
    else if (key == "other") out.other = prior(item.second, key);
    else if (key == "pairs") {
      if (!item.second.IsSequence()) fail_at(yaml, item.second.Mark().line + 1, "'pairs' must be a list of [a, b, prior]");
      for (const auto& pair : item.second) {
        if (!pair.IsSequence() || pair.size() != 3 || !pair[0].IsScalar() || !pair[1].IsScalar())
          fail_at(yaml, pair.Mark().line + 1, "each pair must be [part_class, part_class, prior]");
        out.pairs.push_back({pair[0].Scalar(), pair[1].Scalar(), prior(pair[2], "pairs")});
      }
    } else {
      fail_at(yaml, item.first.Mark().line + 1, fmt::format("unknown key '{}'", key));
    }
  }
  return out;
}

ClothingPrior default_clothing_prior() { return load_clothing_prior(data_dir() / "likelihood" / "clothing_prior.yaml"); }

// One step's data: per atomic region, the histogram of its foreground pixels on the pose.
struct AppearanceModel::Observed {
  std::vector<std::uint32_t> counts;   // [region · kColourBins + bin]
  std::vector<std::uint32_t> pixels;   // [region]
  bool has(int r, int min_pixels) const { return pixels[r] >= static_cast<std::uint32_t>(min_pixels); }
  std::span<const std::uint32_t> histogram(int r) const {
    return {counts.data() + static_cast<std::size_t>(r) * kColourBins, static_cast<std::size_t>(kColourBins)};
  }
};

AppearanceModel::AppearanceModel(const AppearanceOptions& options, ClothingPrior prior)
    : options_(options), prior_(std::move(prior)) {
  options_.validate();
}

AppearanceModel::AppearanceModel(const AppearanceOptions& options)
    : AppearanceModel(options, options.prior_table.empty() ? default_clothing_prior()
                                                            : load_clothing_prior(options.prior_table)) {}

std::vector<LabelledView> labelled_views(const BatchResult& rendered, std::span<const ViewObservation> observations) {
  if (rendered.labels.empty() || static_cast<std::size_t>(rendered.views) < observations.size())
    throw Error(fmt::format("appearance model: {} observations but a render of {} views{}", observations.size(),
                            rendered.views, rendered.labels.empty() ? " without labels" : ""));
  std::vector<LabelledView> out;
  for (std::size_t v = 0; v < observations.size(); ++v) {
    const ViewObservation& obs = observations[v];
    const std::size_t offset = rendered.image_offsets[v];
    out.push_back({{rendered.labels.data() + offset, static_cast<std::size_t>(obs.width) * obs.height}, rendered.rois[v], &obs});
  }
  return out;
}

std::vector<LabelledView> AppearanceModel::render(Renderer& renderer, const Skeleton& skeleton, const BodyModel& body,
                                                  std::span<const double> frame, std::span<const Camera> views,
                                                  std::span<const ViewObservation> observations) {
  if (observations.size() != views.size())
    throw Error(fmt::format("appearance model: {} views but {} observations", views.size(), observations.size()));
  BatchRequest request = label_request(skeleton, body, frame, views);
  request.observations = observations;   // validates the sizes against the cameras
  renderer.render(request, scratch_);
  return labelled_views(scratch_, observations);
}

void AppearanceModel::collect(const BodyModel& body, std::span<const LabelledView> views, Observed& out) const {
  const int regions = body.atomic_region_count();
  out.counts.assign(static_cast<std::size_t>(regions) * kColourBins, 0);
  out.pixels.assign(regions, 0);
  const auto threshold = static_cast<std::uint8_t>(std::lround(255.0 * options_.update_foreground));
  for (const LabelledView& view : views) {
    const ViewObservation& obs = *view.observation;
    if (view.labels.size() != static_cast<std::size_t>(obs.width) * obs.height)
      throw Error(fmt::format("appearance model: {} labels for a {}x{} observation", view.labels.size(), obs.width, obs.height));
    const Roi& roi = view.roi;
    for (int y = roi.y0; y < roi.y1; ++y)
      for (int x = roi.x0; x < roi.x1; ++x) {
        const std::size_t i = static_cast<std::size_t>(y) * obs.width + x;
        const std::uint32_t label = view.labels[i];
        if (label == kBackgroundLabel || obs.foreground[i] < threshold) continue;
        const int r = body.dense_region(label);
        ++out.counts[static_cast<std::size_t>(r) * kColourBins + obs.bins[i]];
        ++out.pixels[r];
      }
  }
}

// Agglomerative merging of the current groups (eq. 9): repeatedly the pair with the largest
// S · prior merges while S · prior > K (or, with target_groups, until that many remain); a merged
// group's histogram is the average of its members' (Roberts: "the average bin value taken from the
// group of similar regions"), and its prior to another group the largest over member pairs.
int AppearanceModel::merge(const BodyModel& body) {
  const int G = groups_.group_count;
  const int regions = body.atomic_region_count();
  std::vector<std::vector<int>> members(G);
  for (int r = 0; r < regions; ++r)
    if (groups_.group_of[r] != kNoGroup) members[groups_.group_of[r]].push_back(r);
  // Table 1 for a pair of regions depends only on their parts (and, on one part, adjacency):
  // looked up per part pair once, not per region pair (~10^5 pairs, most of the update's time).
  const int P = static_cast<int>(body.parts.size());
  std::vector<int> part_of(regions), base(P);
  for (int p = 0; p < P; ++p) {
    base[p] = body.region_base(p);
    for (int r = base[p]; r < base[p] + region_count(body.parts[p]); ++r) part_of[r] = p;
  }
  std::vector<double> part_prior(static_cast<std::size_t>(P) * P, 0.0);
  for (int pa = 0; pa < P; ++pa)
    for (int pb = 0; pb < P; ++pb)
      if (pa != pb) part_prior[static_cast<std::size_t>(pa) * P + pb] = prior_(body, base[pa], base[pb]);
  const auto region_prior = [&](int ra, int rb) {
    const int pa = part_of[ra], pb = part_of[rb];
    if (pa != pb) return part_prior[static_cast<std::size_t>(pa) * P + pb];
    return adjacent_regions(body.parts[pa], ra - base[pa], rb - base[pb]) ? prior_.same_part_adjacent : prior_.same_part;
  };
  std::vector<double> prior(static_cast<std::size_t>(G) * G, 0.0), sim(static_cast<std::size_t>(G) * G, 0.0);
  // S ≤ 1, so under the K rule a pair whose prior is at most K can never merge: its similarity
  // (most of the update's time: most pairs are of unrelated parts) is not needed, and 0 leaves
  // every choice below as it was.
  const auto may_merge = [&](double p) { return options_.target_groups > 0 || p > options_.merge_k; };
  std::vector<std::vector<float>> hist(G);
  for (int g = 0; g < G; ++g)
    hist[g].assign(reference_.begin() + static_cast<std::ptrdiff_t>(g) * kColourBins,
                   reference_.begin() + static_cast<std::ptrdiff_t>(g + 1) * kColourBins);
  const auto at = [G](int a, int b) { return static_cast<std::size_t>(a) * G + b; };
  for (int a = 0; a < G; ++a)
    for (int b = a + 1; b < G; ++b) {
      double p = 0.0;
      for (int ra : members[a])
        for (int rb : members[b]) p = std::max(p, region_prior(ra, rb));
      prior[at(a, b)] = prior[at(b, a)] = p;
      if (may_merge(p)) sim[at(a, b)] = sim[at(b, a)] = similarity(options_.similarity, hist[a], hist[b]);
    }
  // A group whose regions all split off this frame is gone.
  std::vector<bool> alive(G);
  int live = 0, merges = 0;
  for (int g = 0; g < G; ++g) live += (alive[g] = !members[g].empty()) ? 1 : 0;
  while (live > 1) {
    int best_a = -1, best_b = -1;
    double best = -1.0;
    for (int a = 0; a < G; ++a)
      if (alive[a])
        for (int b = a + 1; b < G; ++b)
          if (alive[b] && sim[at(a, b)] * prior[at(a, b)] > best) {
            best = sim[at(a, b)] * prior[at(a, b)];
            best_a = a;
            best_b = b;
          }
    const bool wanted = options_.target_groups > 0 ? live > options_.target_groups : best > options_.merge_k;
    if (!wanted || best_a < 0) break;
    const double wa = static_cast<double>(members[best_a].size()), wb = static_cast<double>(members[best_b].size());
    for (int i = 0; i < kColourBins; ++i)
      hist[best_a][i] = static_cast<float>((wa * hist[best_a][i] + wb * hist[best_b][i]) / (wa + wb));
    members[best_a].insert(members[best_a].end(), members[best_b].begin(), members[best_b].end());
    members[best_b].clear();
    alive[best_b] = false;
    --live;
    ++merges;
    for (int c = 0; c < G; ++c)
      if (alive[c] && c != best_a) {
        prior[at(best_a, c)] = prior[at(c, best_a)] = std::max(prior[at(best_a, c)], prior[at(best_b, c)]);
        sim[at(best_a, c)] = sim[at(c, best_a)] =
            may_merge(prior[at(best_a, c)]) ? similarity(options_.similarity, hist[best_a], hist[c]) : 0.0;
      }
  }
  // Renumber the surviving groups densely, in order of their first member.
  std::vector<int> order;
  for (int g = 0; g < G; ++g)
    if (alive[g]) order.push_back(g);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return *std::min_element(members[a].begin(), members[a].end()) < *std::min_element(members[b].begin(), members[b].end());
  });
  reference_.assign(order.size() * kColourBins, 0.0f);
  for (std::size_t n = 0; n < order.size(); ++n) {
    std::copy(hist[order[n]].begin(), hist[order[n]].end(), reference_.begin() + static_cast<std::ptrdiff_t>(n) * kColourBins);
    for (int r : members[order[n]]) groups_.group_of[r] = static_cast<std::uint16_t>(n);
  }
  groups_.group_count = static_cast<int>(order.size());
  return merges;
}

// Regions never seen with enough pixels join the group holding most of their part's seen
// regions (clothing continues round the part); a part never seen stays without a group.
void AppearanceModel::fill_unseen(const BodyModel& body) {
  for (int p = 0; p < static_cast<int>(body.parts.size()); ++p) {
    const int base = body.region_base(p), count = region_count(body.parts[p]);
    std::vector<int> votes(groups_.group_count, 0);
    for (int r = base; r < base + count; ++r)
      if (groups_.group_of[r] != kNoGroup) ++votes[groups_.group_of[r]];
    const auto best = std::max_element(votes.begin(), votes.end());
    if (best == votes.end() || *best == 0) continue;
    for (int r = base; r < base + count; ++r)
      if (groups_.group_of[r] == kNoGroup) groups_.group_of[r] = static_cast<std::uint16_t>(best - votes.begin());
  }
}

AppearanceSummary AppearanceModel::initialise(Renderer& renderer, const Skeleton& skeleton, const BodyModel& body,
                                              std::span<const double> frame, std::span<const Camera> views,
                                              std::span<const ViewObservation> observations) {
  return initialise(body, render(renderer, skeleton, body, frame, views, observations));
}

AppearanceSummary AppearanceModel::update(Renderer& renderer, const Skeleton& skeleton, const BodyModel& body,
                                          std::span<const double> frame, std::span<const Camera> views,
                                          std::span<const ViewObservation> observations) {
  return update(body, render(renderer, skeleton, body, frame, views, observations));
}

AppearanceSummary AppearanceModel::initialise(const BodyModel& body, std::span<const LabelledView> views) {
  Observed seen;
  collect(body, views, seen);
  const int regions = body.atomic_region_count();
  groups_.group_of.assign(regions, kNoGroup);
  groups_.group_count = 0;
  reference_.clear();
  summary_ = {};
  for (int r = 0; r < regions; ++r) {
    if (!seen.has(r, options_.min_region_pixels)) continue;
    groups_.group_of[r] = static_cast<std::uint16_t>(groups_.group_count++);
    reference_.resize(static_cast<std::size_t>(groups_.group_count) * kColourBins);
    normalise(seen.histogram(r), {reference_.data() + reference_.size() - kColourBins, static_cast<std::size_t>(kColourBins)});
    ++summary_.observed_regions;
  }
  if (groups_.group_count == 0)
    throw Error(fmt::format("appearance model: no body region has {} foreground pixels at the initial pose (is the "
                            "pose in view, and the foreground map set?)",
                            options_.min_region_pixels));
  summary_.merges = merge(body);
  fill_unseen(body);
  summary_.groups = groups_.group_count;
  return summary_;
}

AppearanceSummary AppearanceModel::update(const BodyModel& body, std::span<const LabelledView> views) {
  if (!initialised()) throw Error("appearance model: update() before initialise()");
  if (static_cast<int>(groups_.group_of.size()) != body.atomic_region_count())
    throw Error("appearance model: the body model has a different number of regions than the model was built for");
  Observed seen;
  collect(body, views, seen);
  const int regions = body.atomic_region_count();
  summary_ = {};
  std::vector<float> region_hist(kColourBins);
  // Split first, against the histograms of the last frame: a region whose colours left its group's.
  for (int r = 0; r < regions; ++r) {
    if (!seen.has(r, options_.min_region_pixels)) continue;
    ++summary_.observed_regions;
    const std::uint16_t g = groups_.group_of[r];
    normalise(seen.histogram(r), region_hist);
    if (g != kNoGroup) {
      const std::span<const float> ref(reference_.data() + static_cast<std::size_t>(g) * kColourBins, kColourBins);
      if (similarity(options_.similarity, region_hist, ref) >= options_.split_threshold) continue;
      ++summary_.splits;
    }
    groups_.group_of[r] = static_cast<std::uint16_t>(groups_.group_count++);
    reference_.insert(reference_.end(), region_hist.begin(), region_hist.end());
  }
  // Eq. (12) per group, from the pixels of its seen regions.
  std::vector<std::uint32_t> group_counts(static_cast<std::size_t>(groups_.group_count) * kColourBins, 0);
  std::vector<std::uint32_t> group_pixels(groups_.group_count, 0);
  for (int r = 0; r < regions; ++r) {
    const std::uint16_t g = groups_.group_of[r];
    if (g == kNoGroup || !seen.has(r, options_.min_region_pixels)) continue;
    const auto h = seen.histogram(r);
    for (int i = 0; i < kColourBins; ++i) group_counts[static_cast<std::size_t>(g) * kColourBins + i] += h[i];
    group_pixels[g] += seen.pixels[r];
  }
  const float c = static_cast<float>(options_.update_rate);
  for (int g = 0; g < groups_.group_count; ++g) {
    if (group_pixels[g] == 0) continue;
    normalise({group_counts.data() + static_cast<std::size_t>(g) * kColourBins, static_cast<std::size_t>(kColourBins)},
              region_hist);
    float* ref = reference_.data() + static_cast<std::size_t>(g) * kColourBins;
    for (int i = 0; i < kColourBins; ++i) ref[i] = c * region_hist[i] + (1.0f - c) * ref[i];
  }
  summary_.merges = merge(body);
  summary_.groups = groups_.group_count;
  return summary_;
}

void AppearanceModel::write(cv::FileStorage& fs, const std::string& name) const {
  std::vector<int> group_of(groups_.group_of.begin(), groups_.group_of.end());
  fs << name << "{";
  fs << "group_count" << groups_.group_count << "group_of" << group_of;
  fs << "reference" << cv::Mat(groups_.group_count, kColourBins, CV_32F, const_cast<float*>(reference_.data()));
  fs << "}";
}

void AppearanceModel::read(const cv::FileNode& node) {
  if (node.empty() || !node.isMap()) throw Error("appearance model: the state holds no model");
  int count = 0;
  std::vector<int> group_of;
  cv::Mat reference;
  node["group_count"] >> count;
  node["group_of"] >> group_of;
  node["reference"] >> reference;
  if (count <= 0 || reference.type() != CV_32F || reference.rows != count || reference.cols != kColourBins)
    throw Error("appearance model: the state's groups and histograms are inconsistent");
  for (int g : group_of)
    if (g != kNoGroup && (g < 0 || g >= count)) throw Error("appearance model: the state's group table is out of range");
  groups_.group_count = count;
  groups_.group_of.assign(group_of.begin(), group_of.end());
  reference_.assign(reference.ptr<float>(), reference.ptr<float>() + reference.total());
}

std::size_t AppearanceModel::memory_bytes() const {
  return reference_.capacity() * sizeof(float) + groups_.group_of.capacity() * sizeof(std::uint16_t) +
         scratch_.labels.capacity() * sizeof(std::uint32_t) + scratch_.depth.capacity() * sizeof(float);
}

}  // namespace hypotrack
