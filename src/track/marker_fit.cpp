#include "hypotrack/track/marker_fit.hpp"

#include <algorithm>
#include <fmt/format.h>
#include <numeric>
#include <opencv2/core.hpp>

#include "hypotrack/util/error.hpp"

namespace hypotrack {

void MarkerFitOptions::validate() const {
  if (iterations < 1) throw Error(fmt::format("marker fit: iterations {} must be at least 1", iterations));
  if (!(difference_step > 0.0)) throw Error(fmt::format("marker fit: difference_step {} must be > 0", difference_step));
}

PoseFit fit_pose_least_squares(const PoseSpace& pose, int residual_count, const PoseResiduals& residuals,
                               std::span<const double> start, const MarkerFitOptions& options, std::span<const int> free) {
  options.validate();
  const int n = pose.size();
  if (static_cast<int>(start.size()) != n)
    throw Error(fmt::format("pose fit: {} start values for a pose space of {} DOFs", start.size(), n));
  std::vector<int> dofs(free.begin(), free.end());
  if (dofs.empty()) {
    dofs.resize(static_cast<std::size_t>(n));
    std::iota(dofs.begin(), dofs.end(), 0);
  }
  const int f = static_cast<int>(dofs.size());
  const int m = residual_count;
  std::vector<double> frame(pose.base.size());
  const auto cost_of = [&](std::span<const double> params, cv::Mat& r) {
    pose.to_frame(params, frame);
    residuals(frame, std::span<double>(r.ptr<double>(), static_cast<std::size_t>(m)));
    return r.dot(r);
  };
  const auto clamp = [&](std::vector<double>& params) {
    for (int d = 0; d < n; ++d) {
      const Dof& dof = pose.dofs[d];
      params[d] = std::clamp(dof.angular ? wrap_into_limits(params[d], dof.lower, dof.upper) : params[d], dof.lower, dof.upper);
    }
  };

  std::vector<double> x(start.begin(), start.end());
  clamp(x);
  cv::Mat r(m, 1, CV_64F), r_trial(m, 1, CV_64F), plus(m, 1, CV_64F), minus(m, 1, CV_64F), jacobian(m, f, CV_64F);
  double cost = cost_of(x, r);
  double lambda = 1e-3;
  for (int it = 0; it < options.iterations; ++it) {
    for (int j = 0; j < f; ++j) {
      const int d = dofs[j];
      std::vector<double> p = x;
      p[d] = x[d] + options.difference_step;
      cost_of(p, plus);
      p[d] = x[d] - options.difference_step;
      cost_of(p, minus);
      for (int i = 0; i < m; ++i) jacobian.at<double>(i, j) = (plus.at<double>(i) - minus.at<double>(i)) / (2.0 * options.difference_step);
    }
    const cv::Mat jtj = jacobian.t() * jacobian, jtr = jacobian.t() * r;
    // Levenberg–Marquardt: damp until a step lowers the cost (ten tries, then stop).
    bool moved = false;
    for (int tries = 0; tries < 10 && !moved; ++tries, lambda *= 10.0) {
      cv::Mat a = jtj.clone();
      for (int j = 0; j < f; ++j) a.at<double>(j, j) += lambda * (jtj.at<double>(j, j) + 1e-12);
      cv::Mat delta;
      if (!cv::solve(a, -jtr, delta, cv::DECOMP_CHOLESKY)) continue;
      std::vector<double> trial = x;
      for (int j = 0; j < f; ++j) trial[dofs[j]] += delta.at<double>(j);
      clamp(trial);
      const double c = cost_of(trial, r_trial);
      if (c < cost) {
        x = std::move(trial);
        cost = c;
        r_trial.copyTo(r);
        moved = true;
        lambda = std::max(lambda * 0.01, 1e-9);   // undone by the loop's ×10
      }
    }
    if (!moved) break;
  }
  return {std::move(x), cost};
}

std::vector<double> fit_pose_to_markers(const Skeleton& skeleton, const BodyModel& body, const PoseSpace& pose,
                                        std::span<const glm::dvec3> target, std::span<const double> start,
                                        const MarkerFitOptions& options) {
  if (static_cast<int>(start.size()) != pose.size())
    throw Error(fmt::format("marker fit: {} start values for a pose space of {} DOFs", start.size(), pose.size()));
  if (target.size() != humaneva_marker_names().size())
    throw Error(fmt::format("marker fit: {} target markers, not {}", target.size(), humaneva_marker_names().size()));
  const auto residuals = [&](std::span<const double> frame, std::span<double> r) {
    const std::vector<glm::dvec3> markers = humaneva_markers(skeleton, body, frame);
    for (std::size_t k = 0; k < markers.size(); ++k)
      for (int a = 0; a < 3; ++a) r[3 * k + static_cast<std::size_t>(a)] = markers[k][a] - target[k][a];
  };
  return fit_pose_least_squares(pose, 3 * static_cast<int>(target.size()), residuals, start, options).params;
}

}  // namespace hypotrack
