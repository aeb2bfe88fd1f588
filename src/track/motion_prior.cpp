// Motion priors: constant velocity, and the PCA walking prior (learning, YAML, sampling).
#include "hypotrack/track/motion_prior.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <numeric>
#include <opencv2/core.hpp>
#include <set>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/text_file.hpp"
#include "util/yaml_key.hpp"

namespace hypotrack {
namespace {

void check_rows(const SearchSpace& space, std::span<const double> current, std::span<const double> previous,
                std::span<const double> out) {
  const auto n = static_cast<std::size_t>(space.dims);
  if (current.size() % n != 0 || previous.size() != current.size() || out.size() != current.size())
    throw Error(fmt::format("motion prior: {} current, {} previous, {} output values for {} DOFs", current.size(),
                            previous.size(), out.size(), space.dims));
}

class ConstantVelocity final : public MotionPrior {
public:
  explicit ConstantVelocity(const ConstantVelocityOptions& o) : o_(o) { o_.validate(); }
  std::string name() const override { return "constant_velocity"; }

  void predict(const SearchSpace& space, std::span<const double> current, std::span<const double> previous,
               std::span<double> out) const override {
    check_rows(space, current, previous, out);
    for (std::size_t i = 0; i < current.size(); ++i) out[i] = current[i] + o_.damping * (current[i] - previous[i]);
    space.clamp(out);
  }

  void sample(const SearchSpace& space, std::span<const double> current, std::span<const double> previous, double noise,
              Rng& rng, std::span<double> out) const override {
    predict(space, current, previous, out);
    const auto n = static_cast<std::size_t>(space.dims);
    for (std::size_t i = 0; i < out.size(); ++i) out[i] += noise * o_.noise_steps * space.step[i % n] * rng.normal();
    space.clamp(out);
  }

private:
  ConstantVelocityOptions o_;
};

class PcaPrior final : public MotionPrior {
public:
  PcaPrior(PcaPriorModel model, const SearchSpace& space) : m_(std::move(model)), dims_(space.dims) {
    m_.validate();
    for (const std::string& dof : m_.dofs) {
      const auto it = std::find(space.names.begin(), space.names.end(), dof);
      if (it == space.names.end())
        throw Error(fmt::format("PCA prior ({} skeleton): the search space has no DOF '{}'", m_.family, dof));
      index_.push_back(static_cast<int>(it - space.names.begin()));
    }
    modelled_.assign(static_cast<std::size_t>(space.dims), false);
    for (int d : index_) modelled_[static_cast<std::size_t>(d)] = true;
  }
  std::string name() const override { return "pca"; }

  void predict(const SearchSpace& space, std::span<const double> current, std::span<const double> previous,
               std::span<double> out) const override {
    move(space, current, previous, 0.0, nullptr, out);
  }
  void sample(const SearchSpace& space, std::span<const double> current, std::span<const double> previous, double noise,
              Rng& rng, std::span<double> out) const override {
    move(space, current, previous, noise, &rng, out);
  }

private:
  // Constant velocity, damped, inside the subspace; what lies outside it stays. Noise (when rng
  // is given) per component, then per modelled DOF (residual), then per root DOF, in that order.
  void move(const SearchSpace& space, std::span<const double> current, std::span<const double> previous, double noise,
            Rng* rng, std::span<double> out) const {
    check_rows(space, current, previous, out);
    if (space.dims != dims_) throw Error(fmt::format("PCA prior: bound to {} DOFs, used with {}", dims_, space.dims));
    const auto n = static_cast<std::size_t>(space.dims);
    const std::size_t m = index_.size();
    std::vector<double> x(m), p(m);
    for (std::size_t row = 0; row * n < current.size(); ++row) {
      const auto cur = current.subspan(row * n, n), prev = previous.subspan(row * n, n);
      const auto dst = out.subspan(row * n, n);
      for (std::size_t i = 0; i < m; ++i) {
        x[i] = cur[static_cast<std::size_t>(index_[i])];
        p[i] = prev[static_cast<std::size_t>(index_[i])];
      }
      std::vector<double> c = m_.project(x);
      const std::vector<double> cp = m_.project(p);
      const std::vector<double> on = m_.reconstruct(c);   // x's part inside the subspace
      for (std::size_t k = 0; k < c.size(); ++k) {
        c[k] += m_.damping * (c[k] - cp[k]);
        if (rng) c[k] += noise * m_.step_sigma[k] * rng->normal();
      }
      const std::vector<double> moved = m_.reconstruct(c);
      for (std::size_t i = 0; i < m; ++i) {
        double v = moved[i] + (x[i] - on[i]);
        if (rng) v += noise * m_.residual_sigma * rng->normal();
        dst[static_cast<std::size_t>(index_[i])] = v;
      }
      for (std::size_t d = 0; d < n; ++d) {
        if (modelled_[d]) continue;
        dst[d] = cur[d] + (cur[d] - prev[d]);
        if (rng) dst[d] += noise * m_.root_noise_steps * space.step[d] * rng->normal();
      }
    }
    space.clamp(out);
  }

  PcaPriorModel m_;
  int dims_;
  std::vector<int> index_;
  std::vector<bool> modelled_;
};

double dot(std::span<const double> a, std::span<const double> b) {
  return std::inner_product(a.begin(), a.end(), b.begin(), 0.0);
}

// --- YAML reading with errors naming file, line and key ---
struct YamlReader {
  std::filesystem::path file;
  [[noreturn]] void fail(const YAML::Node& node, const std::string& key, std::string_view why) const {
    fail_at(file, node.Mark().line + 1, fmt::format("'{}' {}", key, why));
  }
  YAML::Node at(const YAML::Node& map, const std::string& key) const {
    const YAML::Node v = map[key];
    if (!v) fail(map, key, "is missing");
    return v;
  }
  template <class T>
  T scalar(const YAML::Node& map, const std::string& key) const {
    const YAML::Node v = at(map, key);
    try {
      return v.as<T>();
    } catch (const YAML::Exception&) {
      fail(v, key, "has the wrong type");
    }
  }
  template <class T>
  std::vector<T> list(const YAML::Node& node, const std::string& key) const {
    if (!node.IsSequence()) fail(node, key, "must be a list");
    std::vector<T> out;
    for (std::size_t i = 0; i < node.size(); ++i) {
      try {
        out.push_back(node[i].as<T>());
      } catch (const YAML::Exception&) {
        fail(node[i], fmt::format("{}[{}]", key, i), "has the wrong type");
      }
    }
    return out;
  }
  template <class T>
  std::vector<T> list(const YAML::Node& map, const char* key) const {
    return list<T>(at(map, key), std::string(key));
  }
};

// Root DOFs are those of the pose space's root joint (root_joint); the walking prior models the rest (the limbs).
bool root_dof(const std::string& dof, const Skeleton& skeleton, int root) {
  const int j = skeleton.find(std::string_view(dof).substr(0, dof.rfind('.')));
  return j < 0 || j == root;
}

}  // namespace

void ConstantVelocityOptions::validate() const {
  if (!(damping >= 0.0 && damping <= 1.0)) throw Error(fmt::format("constant velocity prior: damping = {} must be in [0, 1]", damping));
  if (!(noise_steps >= 0.0) || !std::isfinite(noise_steps))
    throw Error(fmt::format("constant velocity prior: noise_steps = {} must be finite and not negative", noise_steps));
}

std::unique_ptr<MotionPrior> make_constant_velocity_prior(const ConstantVelocityOptions& options) {
  return std::make_unique<ConstantVelocity>(options);
}

void PcaPriorModel::validate() const {
  const std::size_t m = dofs.size();
  auto bad = [](std::string_view field, std::string_view why) { throw Error(fmt::format("PCA prior: {} {}", field, why)); };
  if (m == 0) bad("dofs", "is empty");
  if (mean.size() != m) bad("mean", fmt::format("has {} values for {} dofs", mean.size(), m));
  if (components.empty()) bad("components", "is empty");
  for (std::size_t k = 0; k < components.size(); ++k)
    if (components[k].size() != m) bad(fmt::format("components[{}]", k), fmt::format("has {} values for {} dofs", components[k].size(), m));
  if (variance.size() != components.size()) bad("variance", "needs one value per component");
  // Degrees and file units: beyond ±1e7 (kMaxBvhValue) no prior of a motion.
  const auto finite = [](const std::vector<double>& v) {
    return std::all_of(v.begin(), v.end(), [](double x) { return std::abs(x) <= kMaxBvhValue; });
  };
  if (!finite(mean)) bad("mean", "values must be finite and within ±1e7");
  for (std::size_t k = 0; k < components.size(); ++k)
    if (!finite(components[k])) bad(fmt::format("components[{}]", k), "values must be finite and within ±1e7");
  for (double v : variance)
    if (!(v >= 0.0 && v <= kMaxBvhValue * kMaxBvhValue)) bad("variance", "values must be finite and not negative");
  if (step_sigma.size() != components.size()) bad("step_sigma", "needs one value per component");
  for (double s : step_sigma)
    if (!(s >= 0.0) || !std::isfinite(s)) bad("step_sigma", "values must be finite and not negative");
  if (!(residual_sigma >= 0.0) || !std::isfinite(residual_sigma)) bad("residual_sigma", "must be finite and not negative");
  if (!(damping >= 0.0 && damping <= 1.0)) bad("damping", "must be in [0, 1]");
  if (!(root_noise_steps >= 0.0) || !std::isfinite(root_noise_steps)) bad("root_noise_steps", "must be finite and not negative");
  if (!(frame_rate > 0.0)) bad("frame_rate", "must be positive");
}

std::vector<double> PcaPriorModel::project(std::span<const double> x) const {
  std::vector<double> centred(x.begin(), x.end());
  for (std::size_t i = 0; i < centred.size(); ++i) centred[i] -= mean[i];
  std::vector<double> c(components.size());
  for (std::size_t k = 0; k < c.size(); ++k) c[k] = dot(components[k], centred);
  return c;
}

std::vector<double> PcaPriorModel::reconstruct(std::span<const double> coefficients) const {
  std::vector<double> x = mean;
  for (std::size_t k = 0; k < components.size(); ++k)
    for (std::size_t i = 0; i < x.size(); ++i) x[i] += coefficients[k] * components[k][i];
  return x;
}

void PcaLearnOptions::validate() const {
  if (!(rate > 0.0) || !std::isfinite(rate)) throw Error(fmt::format("prior learn: rate = {} must be positive", rate));
  if (!(variance_kept > 0.0 && variance_kept <= 1.0))
    throw Error(fmt::format("prior learn: variance_kept = {} must be in (0, 1]", variance_kept));
  if (max_components < 0) throw Error("prior learn: max_components must not be negative");
  if (begin < 0 || (end >= 0 && end <= begin)) throw Error(fmt::format("prior learn: frames {}:{} are an empty range", begin, end));
}

PcaPriorModel learn_pca_prior(const std::vector<std::vector<double>>& sequences, const std::vector<std::string>& dofs,
                              double frame_rate, const PcaLearnOptions& options) {
  options.validate();
  const std::size_t m = dofs.size();
  if (m == 0) throw Error("prior learn: no DOFs to model");
  std::size_t frames = 0;
  for (const auto& s : sequences) {
    if (s.size() % m != 0) throw Error(fmt::format("prior learn: a sequence of {} values is not whole {}-DOF frames", s.size(), m));
    if (s.size() / m < 3) throw Error("prior learn: every sequence needs at least 3 frames");
    frames += s.size() / m;
  }
  if (frames < m + 1) throw Error(fmt::format("prior learn: {} frames are too few for {} DOFs", frames, m));

  PcaPriorModel model;
  model.dofs = dofs;
  model.frame_rate = frame_rate;
  model.training_frames = static_cast<int>(frames);
  model.mean.assign(m, 0.0);
  for (const auto& s : sequences)
    for (std::size_t i = 0; i < s.size(); ++i) model.mean[i % m] += s[i] / static_cast<double>(frames);
  cv::Mat cov = cv::Mat::zeros(static_cast<int>(m), static_cast<int>(m), CV_64F);
  for (const auto& s : sequences)
    for (std::size_t f = 0; f * m < s.size(); ++f)
      for (std::size_t a = 0; a < m; ++a)
        for (std::size_t b = 0; b < m; ++b)
          cov.at<double>(static_cast<int>(a), static_cast<int>(b)) +=
              (s[f * m + a] - model.mean[a]) * (s[f * m + b] - model.mean[b]) / static_cast<double>(frames - 1);
  cv::Mat values, vectors;   // descending eigenvalues; eigenvectors as rows
  cv::eigen(cov, values, vectors);
  const double total = cv::sum(cv::max(values, 0.0))[0];
  double kept = 0.0;
  for (int k = 0; k < static_cast<int>(m); ++k) {
    if (options.max_components > 0 && k == options.max_components) break;
    if (total > 0.0 && kept >= options.variance_kept * total) break;
    const double v = std::max(values.at<double>(k), 0.0);
    kept += v;
    std::vector<double> u(m);
    for (std::size_t i = 0; i < m; ++i) u[i] = vectors.at<double>(k, static_cast<int>(i));
    // A fixed sign: the largest entry positive, so the file does not depend on the solver's choice.
    const auto big = std::max_element(u.begin(), u.end(), [](double a, double b) { return std::abs(a) < std::abs(b); });
    if (*big < 0.0)
      for (double& x : u) x = -x;
    model.components.push_back(std::move(u));
    model.variance.push_back(v);
  }

  // Velocity damping by least squares over the coefficient series, then the noise as the
  // standard deviation of what that dynamic leaves unexplained.
  std::vector<std::vector<double>> coeffs;   // per frame, per sequence
  std::vector<std::size_t> starts;
  std::vector<std::vector<double>> residual_steps;
  for (const auto& s : sequences) {
    starts.push_back(coeffs.size());
    for (std::size_t f = 0; f * m < s.size(); ++f) coeffs.push_back(model.project(std::span(s).subspan(f * m, m)));
  }
  starts.push_back(coeffs.size());
  const std::size_t k = model.components.size();
  double num = 0.0, den = 0.0;
  for (std::size_t q = 0; q + 1 < starts.size(); ++q)
    for (std::size_t t = starts[q] + 2; t < starts[q + 1]; ++t)
      for (std::size_t c = 0; c < k; ++c) {
        const double v1 = coeffs[t][c] - coeffs[t - 1][c], v0 = coeffs[t - 1][c] - coeffs[t - 2][c];
        num += v1 * v0;
        den += v0 * v0;
      }
  model.damping = den > 0.0 ? std::clamp(num / den, 0.0, 1.0) : 0.0;
  std::vector<double> sq(k, 0.0);
  double residual_sq = 0.0;
  std::size_t count = 0;
  for (std::size_t q = 0; q + 1 < starts.size(); ++q) {
    const auto& s = sequences[q];
    for (std::size_t t = starts[q] + 2; t < starts[q + 1]; ++t) {
      for (std::size_t c = 0; c < k; ++c) {
        const double e = coeffs[t][c] - coeffs[t - 1][c] - model.damping * (coeffs[t - 1][c] - coeffs[t - 2][c]);
        sq[c] += e * e;
      }
      // The residual outside the subspace stays put in the prior: its change is its noise.
      const std::size_t f = t - starts[q];
      const auto on1 = model.reconstruct(coeffs[t]), on0 = model.reconstruct(coeffs[t - 1]);
      for (std::size_t i = 0; i < m; ++i) {
        const double r = (s[f * m + i] - on1[i]) - (s[(f - 1) * m + i] - on0[i]);
        residual_sq += r * r;
      }
      ++count;
    }
  }
  for (std::size_t c = 0; c < k; ++c) model.step_sigma.push_back(std::sqrt(sq[c] / static_cast<double>(count)));
  model.residual_sigma = std::sqrt(residual_sq / static_cast<double>(count * m));
  model.validate();
  return model;
}

PcaPriorModel learn_pca_prior_from_bvh(const std::vector<std::filesystem::path>& files, const PcaLearnOptions& options) {
  options.validate();
  if (files.empty()) throw Error("prior learn: no BVH files given");
  std::vector<std::vector<double>> sequences;
  std::vector<std::string> dofs;
  std::string family;
  double rate_sum = 0.0;
  PcaPriorModel model;
  for (const auto& file : files) {
    const BvhFile bvh = read_bvh(file);
    const BodyModel body = build_body_model(bvh.skeleton);
    const Motion& motion = bvh.motion;
    if (motion.frame_count < 1) fail_at(file, 0, "has no frames");
    const PoseSpace space = roberts22_pose_space(body, motion.frame(0));
    std::vector<int> keep;
    std::vector<std::string> names;
    for (int d = 0; d < space.size(); ++d)
      if (!root_dof(space.dofs[static_cast<std::size_t>(d)].name, bvh.skeleton, root_joint(space, bvh.skeleton))) {
        keep.push_back(d);
        names.push_back(space.dofs[static_cast<std::size_t>(d)].name);
      }
    if (dofs.empty()) {
      dofs = names;
      family = body.family;
    } else if (names != dofs) {
      fail_at(file, 0, fmt::format("is a '{}' skeleton; the files before it are '{}' (one family per prior)", body.family, family));
    }
    const int stride = std::max(1, static_cast<int>(std::lround(1.0 / (motion.frame_time * options.rate))));
    const int end = options.end < 0 ? motion.frame_count : std::min(options.end, motion.frame_count);
    if (end - options.begin < 3 * stride)
      fail_at(file, 0, fmt::format("frames {}:{} of its {} are too few at {} Hz", options.begin, end, motion.frame_count, options.rate));
    rate_sum += 1.0 / (motion.frame_time * stride);
    std::vector<double> params(static_cast<std::size_t>(space.size())), seq, last;
    for (int f = options.begin; f < end; f += stride) {
      space.from_frame(motion.frame(f), params);
      for (std::size_t i = 0; i < keep.size(); ++i) {
        double v = params[static_cast<std::size_t>(keep[i])];
        // Unwrap: angles continue across ±180° instead of jumping by 360°.
        if (!last.empty()) v -= 360.0 * std::round((v - last[i]) / 360.0);
        seq.push_back(v);
      }
      last.assign(seq.end() - static_cast<std::ptrdiff_t>(keep.size()), seq.end());
    }
    sequences.push_back(std::move(seq));
    model.sources.push_back(file.filename().string());
  }
  PcaPriorModel learned = learn_pca_prior(sequences, dofs, rate_sum / static_cast<double>(files.size()), options);
  learned.family = family;
  learned.sources = std::move(model.sources);
  return learned;
}

void write_pca_prior(const std::filesystem::path& path, const PcaPriorModel& model) {
  model.validate();
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << YAML::Comment("hypotrack PCA motion prior (docs/tracking.md)") << YAML::BeginMap;
  out << YAML::Key << "type" << YAML::Value << "pca";
  out << YAML::Key << "family" << YAML::Value << model.family;
  out << YAML::Key << "frame_rate" << YAML::Value << model.frame_rate;
  out << YAML::Key << "training_frames" << YAML::Value << model.training_frames;
  out << YAML::Key << "sources" << YAML::Value << YAML::Flow << model.sources;
  out << YAML::Key << "damping" << YAML::Value << model.damping;
  out << YAML::Key << "root_noise_steps" << YAML::Value << model.root_noise_steps;
  out << YAML::Key << "residual_sigma" << YAML::Value << model.residual_sigma;
  out << YAML::Key << "dofs" << YAML::Value << YAML::Flow << model.dofs;
  out << YAML::Key << "mean" << YAML::Value << YAML::Flow << model.mean;
  out << YAML::Key << "variance" << YAML::Value << YAML::Flow << model.variance;
  out << YAML::Key << "step_sigma" << YAML::Value << YAML::Flow << model.step_sigma;
  out << YAML::Key << "components" << YAML::Value << YAML::BeginSeq;
  for (const auto& c : model.components) out << YAML::Flow << c;
  out << YAML::EndSeq << YAML::EndMap;
  write_file_atomic(path, [&](std::ostream& s) { s << out.c_str() << "\n"; });
}

PcaPriorModel read_pca_prior(const std::filesystem::path& path) {
  const YAML::Node root = load_yaml(read_text_file(path, text_kind::kMotionPrior), path);
  const YamlReader r{path};
  if (!root.IsMap()) fail_at(path, 0, "is not a YAML map");
  static const std::set<std::string> known{"type", "family", "frame_rate", "training_frames", "sources", "damping",
                                           "root_noise_steps", "residual_sigma", "dofs", "mean", "variance",
                                           "step_sigma", "components"};
  for (const auto& kv : root)
    if (const std::string key = yaml_key(kv.first, path); !known.contains(key)) r.fail(kv.first, key, "is not a key of a PCA prior");
  if (r.scalar<std::string>(root, "type") != "pca") r.fail(root["type"], "type", "must be 'pca'");
  PcaPriorModel m;
  m.family = r.scalar<std::string>(root, "family");
  m.frame_rate = r.scalar<double>(root, "frame_rate");
  m.training_frames = r.scalar<int>(root, "training_frames");
  m.sources = r.list<std::string>(root, "sources");
  m.damping = r.scalar<double>(root, "damping");
  m.root_noise_steps = r.scalar<double>(root, "root_noise_steps");
  m.residual_sigma = r.scalar<double>(root, "residual_sigma");
  m.dofs = r.list<std::string>(root, "dofs");
  m.mean = r.list<double>(root, "mean");
  m.variance = r.list<double>(root, "variance");
  m.step_sigma = r.list<double>(root, "step_sigma");
  const YAML::Node comps = r.at(root, "components");
  if (!comps.IsSequence()) r.fail(comps, "components", "must be a list");
  for (std::size_t k = 0; k < comps.size(); ++k) m.components.push_back(r.list<double>(comps[k], fmt::format("components[{}]", k)));
  try {
    m.validate();
  } catch (const Error& e) {
    fail_at(path, 0, e.what());
  }
  return m;
}

std::unique_ptr<MotionPrior> make_pca_prior(PcaPriorModel model, const SearchSpace& space) {
  return std::make_unique<PcaPrior>(std::move(model), space);
}

}  // namespace hypotrack
