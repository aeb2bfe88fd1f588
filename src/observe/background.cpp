#include "hypotrack/observe/background.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fmt/format.h>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

constexpr float kLutMaxD2 = 256.0f;

// 1 / (R + G + B) for every sum of an 8-bit pixel: a lookup instead of a division per pixel
// (the same float as the division, so results do not change).
const std::array<float, 766>& inverse_sums() {
  static const std::array<float, 766> table = [] {
    std::array<float, 766> t{};
    for (int s = 1; s < 766; ++s) t[s] = 1.0f / static_cast<float>(s);
    return t;
  }();
  return table;
}

// (r, g, I) of one BGR pixel; black counts as r = g = 1/3.
inline cv::Vec3f chroma_intensity(const cv::Vec3b& bgr, const std::array<float, 766>& inverse) {
  const int sum = bgr[0] + bgr[1] + bgr[2];
  if (sum == 0) return {1.0f / 3.0f, 1.0f / 3.0f, 0.0f};
  const float inv = inverse[sum];
  return {bgr[2] * inv, bgr[1] * inv, static_cast<float>(sum) / 3.0f};
}

// Squared Mahalanobis distance of one feature to its pixel's model.
inline float pixel_distance2(const cv::Vec3f& f, const cv::Vec3f& mu, const cv::Vec3f& iv, bool robust, float shadow) {
  const float dr = f[0] - mu[0], dg = f[1] - mu[1], di = f[2] - mu[2];
  const float chroma = dr * dr * iv[0] + dg * dg * iv[1];
  // A shadow darkens a surface without changing its chromaticity (McKenna et al.).
  const bool in_shadow = robust && di < 0.0f && f[2] >= shadow * mu[2];
  return in_shadow ? chroma : chroma + di * di * iv[2];
}

void check_frame(const cv::Mat& bgr, const char* where) {
  if (bgr.empty() || bgr.type() != CV_8UC3)
    throw Error(fmt::format("background model: {} needs an 8-bit BGR frame, got {}", where,
                            bgr.empty() ? std::string("an empty image") : cv::typeToString(bgr.type())));
}

void check_size(cv::Size frame, cv::Size model) {
  if (frame != model)
    throw Error(fmt::format("background model: the frame is {}x{} but the model is {}x{}", frame.width, frame.height,
                            model.width, model.height));
}

}  // namespace

void BackgroundOptions::validate() const {
  const auto need = [](bool ok, const char* field, double value) {
    if (!ok) throw Error(fmt::format("background options: {} = {} is out of range", field, value));
  };
  need(learning_rate >= 0.0 && learning_rate <= 1.0, "learning_rate", learning_rate);
  need(threshold > 0.0 && std::isfinite(threshold), "threshold", threshold);
  need(softness > 0.0 && std::isfinite(softness), "softness", softness);
  // p_f is tabulated up to d = 16 (kLutMaxD2): beyond it every pixel reads as the table's last
  // entry, which must be foreground (threshold 16 gave p_f = ½ to every distant pixel).
  if (threshold + 10.0 * softness > std::sqrt(kLutMaxD2))
    throw Error(fmt::format("background options: threshold = {} with softness {} is out of range (threshold + 10 softness "
                            "must be <= {})", threshold, softness, std::sqrt(kLutMaxD2)));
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
  const auto& inverse = inverse_sums();
  for (int y = 0; y < bgr.rows; ++y) {
    const cv::Vec3b* in = bgr.ptr<cv::Vec3b>(y);
    cv::Vec3f* o = out.ptr<cv::Vec3f>(y);
    for (int x = 0; x < bgr.cols; ++x) o[x] = chroma_intensity(in[x], inverse);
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

void BackgroundModel::initialise(std::span<const cv::Mat> frames, BackgroundInit mode, std::span<const cv::Mat> person) {
  if (frames.empty()) throw Error("background model: no frames to initialise from");
  if (!person.empty() && (person.size() != frames.size() || mode != BackgroundInit::Median))
    throw Error(fmt::format("background model: {} person masks for {} frames (the median only takes them)", person.size(), frames.size()));
  for (const cv::Mat& m : person)
    if (m.type() != CV_8U || m.size() != frames[0].size()) throw Error("background model: a person mask is not 8-bit at the frames' size");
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
  const int frames_n = static_cast<int>(feats.size());
  std::vector<float> values(frames_n), deviations(frames_n);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      for (int c = 0; c < 3; ++c) {
        // The frames where this pixel shows the scene; with too few, the person stood there
        // throughout: the median of all (the person) and the pixel marked unknown.
        int n = 0;
        if (!person.empty())
          for (int i = 0; i < frames_n; ++i)
            if (person[static_cast<std::size_t>(i)].at<std::uint8_t>(y, x) == 0) values[n++] = feats[i].at<cv::Vec3f>(y, x)[c];
        const bool unknown = !person.empty() && n < kMinFramesSeen;
        if (person.empty() || unknown) {
          n = frames_n;
          for (int i = 0; i < n; ++i) values[i] = feats[i].at<cv::Vec3f>(y, x)[c];
        }
        float centre = 0.0f, spread = 0.0f;
        if (mode == BackgroundInit::Mean) {
          double sum = 0.0, sum2 = 0.0;
          for (int i = 0; i < n; ++i) sum += values[i], sum2 += double{values[i]} * values[i];
          centre = static_cast<float>(sum / n);
          spread = static_cast<float>(std::max(0.0, sum2 / n - double{centre} * centre));
        } else {
          // Median and 1.4826 × the median absolute deviation: σ of a Gaussian, robust to the
          // frames where the person covers the pixel.
          std::nth_element(values.begin(), values.begin() + n / 2, values.begin() + n);
          centre = values[n / 2];
          for (int i = 0; i < n; ++i) deviations[i] = std::abs(values[i] - centre);
          std::nth_element(deviations.begin(), deviations.begin() + n / 2, deviations.begin() + n);
          const float sigma = 1.4826f * deviations[n / 2];
          spread = sigma * sigma;
        }
        mean_.at<cv::Vec3f>(y, x)[c] = centre;
        var_.at<cv::Vec3f>(y, x)[c] = unknown ? kUnknownVariance : spread;
      }
  floor_inverse(var_, inv_var_, options_);
}

void BackgroundModel::distance2(const cv::Mat& bgr, cv::Mat& out) const {
  if (!initialised()) throw Error("background model: not initialised");
  const float threshold2 = static_cast<float>(options_.threshold * options_.threshold);
  check_frame(bgr, "distance2");
  check_size(bgr.size(), mean_.size());
  out.create(bgr.size(), CV_32F);
  const float shadow = static_cast<float>(options_.shadow_ratio);
  const bool robust = options_.shadow_robust;
  const auto& inverse = inverse_sums();
  cv::parallel_for_(cv::Range(0, bgr.rows), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      const cv::Vec3b* in = bgr.ptr<cv::Vec3b>(y);
      const cv::Vec3f* mu = mean_.ptr<cv::Vec3f>(y);
      const cv::Vec3f* iv = inv_var_.ptr<cv::Vec3f>(y);
      float* d2 = out.ptr<float>(y);
      const cv::Vec3f* var = var_.ptr<cv::Vec3f>(y);
      for (int x = 0; x < bgr.cols; ++x) {
        d2[x] = var[x][0] == kUnknownVariance ? threshold2 : pixel_distance2(chroma_intensity(in[x], inverse), mu[x], iv[x], robust, shadow);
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
  check_size(bgr.size(), mean_.size());
  probability.create(bgr.size(), CV_8U);
  mask.create(bgr.size(), CV_8U);
  const float threshold2 = static_cast<float>(options_.threshold * options_.threshold);
  const float alpha = static_cast<float>(learning_rate < 0.0 ? options_.learning_rate : learning_rate);
  const float fc = static_cast<float>(options_.min_chroma_sigma * options_.min_chroma_sigma);
  const float fi = static_cast<float>(options_.min_intensity_sigma * options_.min_intensity_sigma);
  const float shadow = static_cast<float>(options_.shadow_ratio);
  const bool robust = options_.shadow_robust;
  const auto& inverse = inverse_sums();
  constexpr float kScale = kLutSize / kLutMaxD2;
  // One pass per row: distance, p_f, mask and update read the pixel and its model once (the
  // distance is the same expression as distance2's, so the results are identical to two passes).
  cv::parallel_for_(cv::Range(0, bgr.rows), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      std::uint8_t* p = probability.ptr<std::uint8_t>(y);
      std::uint8_t* m = mask.ptr<std::uint8_t>(y);
      const cv::Vec3b* in = bgr.ptr<cv::Vec3b>(y);
      cv::Vec3f* mu = mean_.ptr<cv::Vec3f>(y);
      cv::Vec3f* var = var_.ptr<cv::Vec3f>(y);
      cv::Vec3f* iv = inv_var_.ptr<cv::Vec3f>(y);
      for (int x = 0; x < bgr.cols; ++x) {
        if (var[x][0] == kUnknownVariance) {   // never seen without the person: p_f ½, not learned
          p[x] = 128;
          m[x] = 255;
          continue;
        }
        const cv::Vec3f f = chroma_intensity(in[x], inverse);
        const float d2 = pixel_distance2(f, mu[x], iv[x], robust, shadow);
        p[x] = lut_[std::min(kLutSize - 1, static_cast<int>(d2 * kScale))];
        const bool fg = d2 > threshold2;
        m[x] = fg ? 255 : 0;
        if (fg || alpha == 0.0f) continue;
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
  for (const cv::Mat* m : {&mean_, &inv_var_, &var_}) n += m->total() * m->elemSize();
  return n;
}

cv::Mat BackgroundModel::unknown_mask() const {
  cv::Mat out(var_.size(), CV_8U, cv::Scalar(0));
  for (int y = 0; y < var_.rows; ++y) {
    const cv::Vec3f* v = var_.ptr<cv::Vec3f>(y);
    std::uint8_t* o = out.ptr<std::uint8_t>(y);
    for (int x = 0; x < var_.cols; ++x) o[x] = v[x][0] == kUnknownVariance ? 255 : 0;
  }
  return out;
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

namespace {
constexpr std::uint32_t kStateMagic = 0x47425448;   // "HTBG" little-endian
constexpr std::uint32_t kStateVersion = 1;
static_assert(std::endian::native == std::endian::little, "the background state's byte layout is little-endian");
}  // namespace

BackgroundModel::ByteParts BackgroundModel::byte_parts() const {
  // The model's images are allocated whole (never views), hence continuous.
  const std::size_t plane = mean_.total() * mean_.elemSize();
  const auto bytes = [&](const cv::Mat& m) { return std::span<const std::uint8_t>(plane > 0 ? m.ptr() : nullptr, plane); };
  return {{kStateMagic, kStateVersion, static_cast<std::uint32_t>(mean_.cols), static_cast<std::uint32_t>(mean_.rows)},
          bytes(mean_),
          bytes(var_)};
}

std::vector<std::uint8_t> BackgroundModel::to_bytes() const {
  const ByteParts parts = byte_parts();
  // Appended, not sized then copied over: zeroing megabytes first would double the cost.
  std::vector<std::uint8_t> out;
  out.reserve(sizeof(parts.header) + parts.mean.size() + parts.var.size());
  for (const auto part : parts.spans()) out.insert(out.end(), part.begin(), part.end());
  return out;
}

void BackgroundModel::from_bytes(std::span<const std::uint8_t> bytes) {
  std::uint32_t header[4] = {};
  if (bytes.size() < sizeof(header)) throw Error("background model: the state is shorter than its header");
  std::memcpy(header, bytes.data(), sizeof(header));
  if (header[0] != kStateMagic || header[1] != kStateVersion)
    throw Error(fmt::format("background model: the state is not a version-{} background model", kStateVersion));
  const int width = static_cast<int>(header[2]), height = static_cast<int>(header[3]);
  const std::size_t plane = std::size_t{header[2]} * header[3] * sizeof(cv::Vec3f);
  if (width <= 0 || height <= 0 || bytes.size() != sizeof(header) + 2 * plane)
    throw Error(fmt::format("background model: the state holds {} bytes, a {}x{} model needs {}", bytes.size(), width, height,
                            sizeof(header) + 2 * plane));
  cv::Mat mean(height, width, CV_32FC3), var(height, width, CV_32FC3);
  std::memcpy(mean.ptr(), bytes.data() + sizeof(header), plane);
  std::memcpy(var.ptr(), bytes.data() + sizeof(header) + plane, plane);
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
