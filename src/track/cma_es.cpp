#include "cma_es.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/core.hpp>

namespace hypotrack::track_detail {

CmaResult cma_search(const SearchSpace& space, Evaluator& eval, std::span<const double> start, double start_score,
                     const CmaSettings& settings, Rng& rng, Evaluator* coarse) {
  const int n = space.dims;
  const auto un = static_cast<std::size_t>(n);
  const int lambda = settings.population;
  const int mu = lambda / 2;
  // Recombination weights and the learning rates of Hansen's tutorial (2016), eqs. 49-58.
  std::vector<double> w(static_cast<std::size_t>(mu));
  for (int i = 0; i < mu; ++i) w[static_cast<std::size_t>(i)] = std::log(mu + 0.5) - std::log(i + 1.0);
  const double wsum = std::accumulate(w.begin(), w.end(), 0.0);
  for (double& v : w) v /= wsum;
  const double mu_eff = 1.0 / std::inner_product(w.begin(), w.end(), w.begin(), 0.0);
  const double c_sigma = (mu_eff + 2.0) / (n + mu_eff + 5.0);
  const double d_sigma = 1.0 + 2.0 * std::max(0.0, std::sqrt((mu_eff - 1.0) / (n + 1.0)) - 1.0) + c_sigma;
  const double c_c = (4.0 + mu_eff / n) / (n + 4.0 + 2.0 * mu_eff / n);
  const double c_1 = 2.0 / ((n + 1.3) * (n + 1.3) + mu_eff);
  const double c_mu = std::min(1.0 - c_1, 2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((n + 2.0) * (n + 2.0) + mu_eff));
  const double chi_n = std::sqrt(static_cast<double>(n)) * (1.0 - 1.0 / (4.0 * n) + 1.0 / (21.0 * n * n));

  // m: the mean in step units relative to the start; C = B diag(D²) Bᵀ.
  cv::Mat m = cv::Mat::zeros(n, 1, CV_64F), p_sigma = m.clone(), p_c = m.clone();
  cv::Mat C = cv::Mat::eye(n, n, CV_64F), B = C.clone(), D = cv::Mat::ones(n, 1, CV_64F);
  double sigma = settings.sigma;
  CmaResult best{std::vector<double>(start.begin(), start.end()), start_score, start_score, 0, sigma};

  std::vector<double> batch(static_cast<std::size_t>(lambda) * un);
  cv::Mat Y(lambda, n, CV_64F);    // each sample's step from m, in step units, before sigma
  const int coarse_generations = coarse != nullptr ? settings.coarse_generations : 0;
  // After the coarse generations: the start and the best so far rescored with `eval`, the better kept.
  const auto to_fine = [&] {
    std::vector<double> pair(start.begin(), start.end());
    pair.insert(pair.end(), best.x.begin(), best.x.end());
    const std::vector<double> f = eval(pair);
    best.start_score = f[0];
    if (f[0] >= f[1]) best.x.assign(start.begin(), start.end());
    best.score = std::max(f[0], f[1]);
  };
  for (int g = 0; g < settings.generations; ++g) {
    if (g > 0 && g == coarse_generations) to_fine();
    for (int k = 0; k < lambda; ++k) {
      cv::Mat z(n, 1, CV_64F);
      for (int d = 0; d < n; ++d) z.at<double>(d) = D.at<double>(d) * rng.normal();
      const cv::Mat y = B * z;
      for (int d = 0; d < n; ++d) {
        const auto i = static_cast<std::size_t>(k) * un + static_cast<std::size_t>(d);
        batch[i] = start[static_cast<std::size_t>(d)] + (m.at<double>(d) + sigma * y.at<double>(d)) * space.step[static_cast<std::size_t>(d)];
      }
    }
    space.clamp(batch);
    const std::vector<double> f = g < coarse_generations ? (*coarse)(batch) : eval(batch);
    // The clamped samples are what was scored: the update learns from those.
    for (int k = 0; k < lambda; ++k)
      for (int d = 0; d < n; ++d) {
        const auto i = static_cast<std::size_t>(k) * un + static_cast<std::size_t>(d);
        Y.at<double>(k, d) = ((batch[i] - start[static_cast<std::size_t>(d)]) / space.step[static_cast<std::size_t>(d)] - m.at<double>(d)) / sigma;
      }
    std::vector<int> order(static_cast<std::size_t>(lambda));
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return f[static_cast<std::size_t>(a)] > f[static_cast<std::size_t>(b)]; });
    if (f[static_cast<std::size_t>(order[0])] > best.score) {
      best.score = f[static_cast<std::size_t>(order[0])];
      best.x.assign(batch.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(order[0]) * un),
                    batch.begin() + static_cast<std::ptrdiff_t>(static_cast<std::size_t>(order[0] + 1) * un));
    }

    cv::Mat y_w = cv::Mat::zeros(n, 1, CV_64F);
    for (int i = 0; i < mu; ++i) y_w += w[static_cast<std::size_t>(i)] * Y.row(order[static_cast<std::size_t>(i)]).t();
    m += sigma * y_w;
    // C^{-1/2} y_w = B D^{-1} Bᵀ y_w.
    cv::Mat inv_sqrt = B.t() * y_w;
    for (int d = 0; d < n; ++d) inv_sqrt.at<double>(d) /= D.at<double>(d);
    inv_sqrt = B * inv_sqrt;
    p_sigma = (1.0 - c_sigma) * p_sigma + std::sqrt(c_sigma * (2.0 - c_sigma) * mu_eff) * inv_sqrt;
    const double ps_norm = cv::norm(p_sigma);
    const bool h_sigma = ps_norm / std::sqrt(1.0 - std::pow(1.0 - c_sigma, 2.0 * (g + 1))) < (1.4 + 2.0 / (n + 1.0)) * chi_n;
    p_c = (1.0 - c_c) * p_c + (h_sigma ? std::sqrt(c_c * (2.0 - c_c) * mu_eff) : 0.0) * y_w;
    cv::Mat rank_mu = cv::Mat::zeros(n, n, CV_64F);
    for (int i = 0; i < mu; ++i) {
      const cv::Mat yi = Y.row(order[static_cast<std::size_t>(i)]).t();
      rank_mu += w[static_cast<std::size_t>(i)] * (yi * yi.t());
    }
    C = (1.0 - c_1 - c_mu) * C + c_1 * (p_c * p_c.t() + (h_sigma ? 0.0 : c_c * (2.0 - c_c)) * C) + c_mu * rank_mu;
    sigma *= std::exp(c_sigma / d_sigma * (ps_norm / chi_n - 1.0));
    // C = B diag(D²) Bᵀ (cv::eigen gives eigenvectors as rows).
    cv::Mat values, vectors;
    cv::Mat sym = 0.5 * (C + C.t());
    cv::eigen(sym, values, vectors);
    B = vectors.t();
    for (int d = 0; d < n; ++d) D.at<double>(d) = std::sqrt(std::max(values.at<double>(d), 1e-20));
    best.generations = g + 1;
    best.final_sigma = sigma;
  }
  if (coarse_generations > 0 && coarse_generations == settings.generations) to_fine();
  return best;
}

}  // namespace hypotrack::track_detail
