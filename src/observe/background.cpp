#include "hypotrack/observe/background.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

constexpr float kLutMaxD2 = 256.0f;

// (r, g, I) of one BGR pixel; black counts as r = g = 1/3.
inline cv::Vec3f chroma_intensity(const cv::Vec3b& bgr) {
  const float b = bgr[0], g = bgr[1], r = bgr[2];
  const float s = r + g + b;
  if (s <= 0.0f) return {1.0f / 3.0f, 1.0f / 3.0f, 0.0f};
  const float inv = 1.0f / s;
  return {r * inv, g * inv, s / 3.0f};
}

void check_frame(const cv::Mat& bgr, const char* where) {
  if (bgr.empty() || bgr.type() != CV_8UC3)
    throw Error(fmt::format("background model: {} needs an 8-bit BGR frame, got {}", where,
                            bgr.empty() ? std::string("an empty image") : cv::typeToString(bgr.type())));
}

}  // namespace

void BackgroundOptions::validate() const {
  const auto need = [](bool ok, const char* field, double value) {
    if (!ok) throw Error(fmt::format("background options: {} = {} is out of range", field, value));
  };
  need(learning_rate >= 0.0 && learning_rate <= 1.0, "learning_rate", learning_rate);
  need(threshold > 0.0 && std::isfinite(threshold), "threshold", threshold);
  need(softness > 0.0 && std::isfinite(softness), "softness", softness);
  need(min_chroma_sigma > 0.0 && min_chroma_sigma < 1.0, "min_chroma_sigma", min_chroma_sigma);
  need(min_intensity_sigma > 0.0 && min_intensity_sigma < 255.0, "min_intensity_sigma", min_intensity_sigma);
  need(shadow_ratio > 0.0 && shadow_ratio < 1.0, "shadow_ratio", shadow_ratio);
}

BackgroundModel::BackgroundModel(const BackgroundOptions& options) : options_(options) {
  options_.validate();
  for (int i = 0; i < kLutSize; ++i) {
    const double d = std::sqrt((i + 0.5) * kLutMaxD2 / kLutSize);
    const double p = 1.0 / (1.0 + std::exp(-(d - options_.threshold) / options_.softness));
    lut_[i] = static_cast<std::uint8_t>(std::lround(255.0 * p));
  }
}

void BackgroundModel::features(const cv::Mat& bgr, cv::Mat& out) {
  check_frame(bgr, "features");
  out.create(bgr.size(), CV_32FC3);
  for (int y = 0; y < bgr.rows; ++y) {
    const cv::Vec3b* in = bgr.ptr<cv::Vec3b>(y);
    cv::Vec3f* o = out.ptr<cv::Vec3f>(y);
    for (int x = 0; x < bgr.cols; ++x) o[x] = chroma_intensity(in[x]);
  }
}

namespace {

void floor_inverse(const cv::Mat& var, cv::Mat& inv_var, const BackgroundOptions& o) {
  inv_var.create(var.size(), CV_32FC3);
  const float fc = static_cast<float>(o.min_chroma_sigma * o.min_chroma_sigma);
  const float fi = static_cast<float>(o.min_intensity_sigma * o.min_intensity_sigma);
  for (int y = 0; y < var.rows; ++y) {
    const cv::Vec3f* v = var.ptr<cv::Vec3f>(y);
    cv::Vec3f* iv = inv_var.ptr<cv::Vec3f>(y);
    for (int x = 0; x < var.cols; ++x)
      iv[x] = cv::Vec3f(1.0f / std::max(v[x][0], fc), 1.0f / std::max(v[x][1], fc), 1.0f / std::max(v[x][2], fi));
  }
}

}  // namespace

void BackgroundModel::initialise(std::span<const cv::Mat> frames, BackgroundInit mode) {
  if (frames.empty()) throw Error("background model: no frames to initialise from");
  std::vector<cv::Mat> feats(frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    check_frame(frames[i], "initialise");
    if (frames[i].size() != frames[0].size())
      throw Error(fmt::format("background model: initialisation frame {} is {}x{}, frame 0 is {}x{}", i, frames[i].cols,
                              frames[i].rows, frames[0].cols, frames[0].rows));
    features(frames[i], feats[i]);
  }
  const cv::Size size = frames[0].size();
  mean_.create(size, CV_32FC3);
  var_.create(size, CV_32FC3);
  const int n = static_cast<int>(feats.size());
  std::vector<float> values(n), deviations(n);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      for (int c = 0; c < 3; ++c) {
        for (int i = 0; i < n; ++i) values[i] = feats[i].at<cv::Vec3f>(y, x)[c];
        float centre = 0.0f, spread = 0.0f;
        if (mode == BackgroundInit::Mean) {
          double sum = 0.0, sum2 = 0.0;
          for (float v : values) sum += v, sum2 += double{v} * v;
          centre = static_cast<float>(sum / n);
          spread = static_cast<float>(std::max(0.0, sum2 / n - double{centre} * centre));
        } else {
          // Median and 1.4826 × the median absolute deviation: σ of a Gaussian, robust to the
          // frames where the person covers the pixel.
          std::nth_element(values.begin(), values.begin() + n / 2, values.end());
          centre = values[n / 2];
          for (int i = 0; i < n; ++i) deviations[i] = std::abs(values[i] - centre);
          std::nth_element(deviations.begin(), deviations.begin() + n / 2, deviations.end());
          const float sigma = 1.4826f * deviations[n / 2];
          spread = sigma * sigma;
        }
        mean_.at<cv::Vec3f>(y, x)[c] = centre;
        var_.at<cv::Vec3f>(y, x)[c] = spread;
      }
  floor_inverse(var_, inv_var_, options_);
}

void BackgroundModel::distance2(const cv::Mat& bgr, cv::Mat& out) const {
  if (!initialised()) throw Error("background model: not initialised");
  check_frame(bgr, "distance2");
  if (bgr.size() != mean_.size())
    throw Error(fmt::format("background model: the frame is {}x{} but the model is {}x{}", bgr.cols, bgr.rows,
                            mean_.cols, mean_.rows));
  out.create(bgr.size(), CV_32F);
  const float shadow = static_cast<float>(options_.shadow_ratio);
  const bool robust = options_.shadow_robust;
  cv::parallel_for_(cv::Range(0, bgr.rows), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      const cv::Vec3b* in = bgr.ptr<cv::Vec3b>(y);
      const cv::Vec3f* mu = mean_.ptr<cv::Vec3f>(y);
      const cv::Vec3f* iv = inv_var_.ptr<cv::Vec3f>(y);
      float* d2 = out.ptr<float>(y);
      for (int x = 0; x < bgr.cols; ++x) {
        const cv::Vec3f f = chroma_intensity(in[x]);
        const float dr = f[0] - mu[x][0], dg = f[1] - mu[x][1], di = f[2] - mu[x][2];
        const float chroma = dr * dr * iv[x][0] + dg * dg * iv[x][1];
        // A shadow darkens a surface without changing its chromaticity (McKenna et al.).
        const bool in_shadow = robust && di < 0.0f && f[2] >= shadow * mu[x][2];
        d2[x] = in_shadow ? chroma : chroma + di * di * iv[x][2];
      }
    }
  });
}

void BackgroundModel::apply(const cv::Mat& bgr, cv::Mat& probability, cv::Mat& mask, double learning_rate) {
  check_frame(bgr, "apply");
  if (!initialised()) {
    const cv::Mat one[1] = {bgr};
    initialise(one, BackgroundInit::Mean);
  }
  distance2(bgr, d2_);
  probability.create(bgr.size(), CV_8U);
  mask.create(bgr.size(), CV_8U);
  const float threshold2 = static_cast<float>(options_.threshold * options_.threshold);
  const float alpha = static_cast<float>(learning_rate < 0.0 ? options_.learning_rate : learning_rate);
  const float fc = static_cast<float>(options_.min_chroma_sigma * options_.min_chroma_sigma);
  const float fi = static_cast<float>(options_.min_intensity_sigma * options_.min_intensity_sigma);
  constexpr float kScale = kLutSize / kLutMaxD2;
  cv::parallel_for_(cv::Range(0, bgr.rows), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      const float* d2 = d2_.ptr<float>(y);
      std::uint8_t* p = probability.ptr<std::uint8_t>(y);
      std::uint8_t* m = mask.ptr<std::uint8_t>(y);
      const cv::Vec3b* in = bgr.ptr<cv::Vec3b>(y);
      cv::Vec3f* mu = mean_.ptr<cv::Vec3f>(y);
      cv::Vec3f* var = var_.ptr<cv::Vec3f>(y);
      cv::Vec3f* iv = inv_var_.ptr<cv::Vec3f>(y);
      for (int x = 0; x < bgr.cols; ++x) {
        p[x] = lut_[std::min(kLutSize - 1, static_cast<int>(d2[x] * kScale))];
        const bool fg = d2[x] > threshold2;
        m[x] = fg ? 255 : 0;
        if (fg || alpha == 0.0f) continue;
        const cv::Vec3f f = chroma_intensity(in[x]);
        for (int c = 0; c < 3; ++c) {
          const float d = f[c] - mu[x][c];
          mu[x][c] += alpha * d;
          var[x][c] += alpha * (d * d - var[x][c]);
          iv[x][c] = 1.0f / std::max(var[x][c], c < 2 ? fc : fi);
        }
      }
    }
  });
}

std::size_t BackgroundModel::memory_bytes() const {
  std::size_t n = sizeof(*this);
  for (const cv::Mat* m : {&mean_, &inv_var_, &var_, &feat_, &d2_}) n += m->total() * m->elemSize();
  return n;
}

cv::Mat BackgroundModel::background_image() const {
  cv::Mat out(mean_.size(), CV_8UC3, cv::Scalar::all(0));
  for (int y = 0; y < mean_.rows; ++y)
    for (int x = 0; x < mean_.cols; ++x) {
      const cv::Vec3f f = mean_.at<cv::Vec3f>(y, x);
      const float s = 3.0f * f[2];
      const float r = f[0] * s, g = f[1] * s, b = s - r - g;
      out.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<std::uint8_t>(b), cv::saturate_cast<std::uint8_t>(g),
                                          cv::saturate_cast<std::uint8_t>(r));
    }
  return out;
}

void BackgroundModel::write(cv::FileStorage& fs, const std::string& name) const {
  fs << name << "{";
  fs << "learning_rate" << options_.learning_rate << "threshold" << options_.threshold << "softness" << options_.softness
     << "shadow_robust" << static_cast<int>(options_.shadow_robust) << "mean" << mean_ << "variance" << var_;
  fs << "}";
}

void BackgroundModel::read(const cv::FileNode& node) {
  if (node.empty() || !node.isMap()) throw Error("background model: the state holds no model");
  cv::Mat mean, var;
  node["mean"] >> mean;
  node["variance"] >> var;
  if (mean.empty() || mean.type() != CV_32FC3 || var.size() != mean.size() || var.type() != CV_32FC3)
    throw Error("background model: the state's mean and variance are missing or inconsistent");
  mean_ = mean;
  var_ = var;
  floor_inverse(var_, inv_var_, options_);
}

double mask_iou(const cv::Mat& a, const cv::Mat& b, int min_union) {
  if (a.size() != b.size() || a.type() != CV_8U || b.type() != CV_8U)
    throw Error("mask_iou: the masks must be 8-bit images of one size");
  cv::Mat oa, ob;
  cv::morphologyEx(a, oa, cv::MORPH_OPEN, cv::Mat());
  cv::morphologyEx(b, ob, cv::MORPH_OPEN, cv::Mat());
  const double inter = cv::countNonZero(oa & ob), uni = cv::countNonZero(oa | ob);
  return uni < min_union || uni == 0 ? -1.0 : inter / uni;
}

}  // namespace hypotrack
