#include "hypotrack/io/frames.hpp"

#include <algorithm>
#include <charconv>
#include <cctype>
#include <fmt/format.h>
#include <memory>
#include <mutex>
#include <set>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "hypotrack/io/calibration.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/text_file.hpp"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/log.h>
}

namespace hypotrack {

Undistorter::Undistorter(const Camera& camera) : name_(camera.name), size_(camera.width, camera.height) {
  validate(camera, "undistortion");
  const bool distorted = std::any_of(camera.distortion.begin(), camera.distortion.end(), [](double d) { return d != 0.0; });
  if (!distorted) return;
  // The same maps cv::undistort builds on every call; float maps keep sub-pixel accuracy.
  const cv::Mat k(opencv_camera_matrix(camera));
  cv::initUndistortRectifyMap(k, opencv_distortion(camera), cv::noArray(), k, size_, CV_32FC1, map_x_, map_y_);
}

cv::Mat Undistorter::apply(const cv::Mat& frame) const {
  if (frame.size() != size_)
    throw Error(fmt::format("undistortion: camera '{}' is {}x{} but the frame is {}x{}", name_, size_.width,
                            size_.height, frame.cols, frame.rows));
  if (map_x_.empty()) return frame.clone();
  cv::Mat out;
  cv::remap(frame, out, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  return out;
}

cv::Mat undistort_frame(const Camera& camera, const cv::Mat& bgr) { return Undistorter(camera).apply(bgr); }

namespace {

bool is_image(const std::filesystem::path& path) {
  try {
    return cv::haveImageReader(path.string());
  } catch (const cv::Exception&) {
    return false;
  }
}

bool has_image_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg";
}

// The files of a numbered pattern, from 0 or 1 up to the first gap.
std::vector<std::filesystem::path> pattern_files(const FramePattern& pattern) {
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  const int first = std::filesystem::is_regular_file(pattern.name(0), ec) ? 0 : 1;
  for (int i = first; std::filesystem::is_regular_file(pattern.name(i), ec); ++i) files.push_back(pattern.name(i));
  return files;
}

int parse_int(std::string_view text, std::string_view whole) {
  int value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size())
    throw Error(fmt::format("--frames '{}': '{}' is not an integer (expected A:B[:STEP])", whole, text));
  return value;
}

// The checks' decoders log what OpenCV's decoder of the same file logs already: their messages
// are dropped, every other one goes to FFmpeg's default logger as before.
std::mutex g_quiet_mutex;
std::set<const void*> g_quiet;

extern "C" void log_unless_quiet(void* context, int level, const char* format, va_list args) {
  {
    const std::lock_guard lock(g_quiet_mutex);
    if (g_quiet.count(context) != 0) return;
  }
  av_log_default_callback(context, level, format, args);
}

}  // namespace

// FFmpeg conceals the damage in a frame it can decode only in part (a corrupted slice: "Error at
// MB ...") and OpenCV's VideoCapture returns that frame like any other. The decoder marks it
// (AVFrame::decode_error_flags), which VideoCapture does not pass on; so a second decoder of the
// same file (libavformat and libavcodec, the libraries VideoCapture decodes with) runs in step with
// it, one frame per frame VideoCapture returns, to read the marks.
class VideoReader::DamageCheck {
public:
  // Null when FFmpeg cannot open the file by itself (VideoCapture's verdict stands then).
  static std::shared_ptr<DamageCheck> open(const std::filesystem::path& path) {
    auto check = std::shared_ptr<DamageCheck>(new DamageCheck);
    if (avformat_open_input(&check->format_, path.c_str(), nullptr, nullptr) < 0) return nullptr;
    if (avformat_find_stream_info(check->format_, nullptr) < 0) return nullptr;
    const AVCodec* codec = nullptr;
    check->stream_ = av_find_best_stream(check->format_, AVMEDIA_TYPE_VIDEO, -1, -1, &codec, 0);
    if (check->stream_ < 0 || !codec) return nullptr;
    check->codec_ = avcodec_alloc_context3(codec);
    check->packet_ = av_packet_alloc();
    check->frame_ = av_frame_alloc();
    if (!check->codec_ || !check->packet_ || !check->frame_ ||
        avcodec_parameters_to_context(check->codec_, check->format_->streams[check->stream_]->codecpar) < 0)
      return nullptr;
    check->codec_->thread_count = 1;   // one context to keep quiet (frame threads log from copies)
    {
      static std::once_flag installed;
      std::call_once(installed, [] { av_log_set_callback(log_unless_quiet); });
      const std::lock_guard lock(g_quiet_mutex);
      g_quiet.insert(check->codec_);
      g_quiet.insert(check->format_);
    }
    if (avcodec_open2(check->codec_, codec, nullptr) < 0) return nullptr;
    return check;
  }

  ~DamageCheck() {
    {
      const std::lock_guard lock(g_quiet_mutex);
      g_quiet.erase(codec_);
      g_quiet.erase(format_);
    }
    av_frame_free(&frame_);
    av_packet_free(&packet_);
    avcodec_free_context(&codec_);
    avformat_close_input(&format_);
  }

  // Whether the decoder's next frame is marked damaged; false past the last one.
  bool next_damaged() {
    for (;;) {
      const int got = avcodec_receive_frame(codec_, frame_);
      if (got == 0) {
        const bool damaged = frame_->decode_error_flags != 0 || (frame_->flags & AV_FRAME_FLAG_CORRUPT) != 0;
        av_frame_unref(frame_);
        return damaged;
      }
      if (got != AVERROR(EAGAIN)) return false;   // the end, or a decoder that gave up
      if (av_read_frame(format_, packet_) < 0) {
        if (flushed_) return false;
        flushed_ = true;
        avcodec_send_packet(codec_, nullptr);   // drain the frames the decoder holds back
        continue;
      }
      if (packet_->stream_index == stream_) avcodec_send_packet(codec_, packet_);   // a bad packet: no frame from it
      av_packet_unref(packet_);
    }
  }

private:
  DamageCheck() = default;
  AVFormatContext* format_ = nullptr;
  AVCodecContext* codec_ = nullptr;
  AVPacket* packet_ = nullptr;
  AVFrame* frame_ = nullptr;
  int stream_ = -1;
  bool flushed_ = false;
};

std::optional<FramePattern> FramePattern::parse(std::string_view text) {
  FramePattern pattern;
  std::string* part = &pattern.prefix_;
  bool number = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '%') {
      *part += text[i];
      continue;
    }
    if (i + 1 < text.size() && text[i + 1] == '%') {
      *part += '%';
      ++i;
      continue;
    }
    // %d or %0Nd (N one or two digits), once.
    std::size_t k = i + 1;
    int width = 0;
    if (k < text.size() && text[k] == '0') {
      const std::size_t digits = k + 1;
      for (k = digits; k < text.size() && k < digits + 2 && std::isdigit(static_cast<unsigned char>(text[k])); ++k)
        width = width * 10 + (text[k] - '0');
      if (k == digits) return std::nullopt;
    }
    if (number || k >= text.size() || text[k] != 'd') return std::nullopt;
    number = true;
    pattern.width_ = width;
    part = &pattern.suffix_;
    i = k;
  }
  if (!number) return std::nullopt;
  return pattern;
}

std::filesystem::path FramePattern::name(int index) const {
  return prefix_ + fmt::format("{:0{}d}", index, width_) + suffix_;
}

std::string FrameRange::to_string() const {
  return stop < 0 ? fmt::format("{}::{}", start, step) : fmt::format("{}:{}:{}", start, stop, step);
}

FrameRange parse_frame_range(std::string_view text) {
  FrameRange range;
  std::vector<std::string_view> fields;
  for (std::size_t begin = 0;;) {
    const std::size_t colon = text.find(':', begin);
    fields.push_back(text.substr(begin, colon == std::string_view::npos ? std::string_view::npos : colon - begin));
    if (colon == std::string_view::npos) break;
    begin = colon + 1;
  }
  if (fields.size() > 3 || (fields.size() == 1 && fields[0].empty() && !text.empty()))
    throw Error(fmt::format("--frames '{}': expected A:B[:STEP]", text));
  if (fields.size() == 1 && !fields[0].empty())
    throw Error(fmt::format("--frames '{}': expected A:B[:STEP] (a single number is ambiguous)", text));
  if (fields.size() >= 1 && !fields[0].empty()) range.start = parse_int(fields[0], text);
  if (fields.size() >= 2 && !fields[1].empty()) range.stop = parse_int(fields[1], text);
  if (fields.size() == 3 && !fields[2].empty()) range.step = parse_int(fields[2], text);
  if (range.start < 0) throw Error(fmt::format("--frames '{}': the start must be >= 0", text));
  if (fields.size() >= 2 && !fields[1].empty() && range.stop < range.start)
    throw Error(fmt::format("--frames '{}': the stop must be >= the start", text));
  if (range.step < 1) throw Error(fmt::format("--frames '{}': the step must be >= 1", text));
  return range;
}

VideoReader::VideoReader(const std::filesystem::path& path) : path_(path) {
  std::error_code ec;
  // A file or folder of that name is opened as it is, whatever '%' its name has.
  const bool exists = std::filesystem::exists(path, ec);
  const std::optional<FramePattern> pattern = exists ? std::nullopt : FramePattern::parse(path.string());
  if (pattern || std::filesystem::is_directory(path, ec)) {
    if (pattern) {
      files_ = pattern_files(*pattern);
    } else {
      // Every image name but a folder's: one that cannot be read (a symbolic-link loop, a FIFO)
      // is refused when its frame is read, not skipped as if the sequence lacked that frame.
      for (const auto& entry : std::filesystem::directory_iterator(path, ec))
        if (std::error_code entry_ec; has_image_extension(entry.path()) && !entry.is_directory(entry_ec))
          files_.push_back(entry.path());
      std::sort(files_.begin(), files_.end());
    }
    if (files_.empty()) fail_at(path, 0, "no image files (PNG or JPEG) in this sequence");
    const cv::Mat first = read_image(files_.front(), cv::IMREAD_COLOR);
    if (first.empty()) fail_at(files_.front(), 0, "frame 0: cannot decode the image");
    info_ = {first.cols, first.rows, static_cast<int>(files_.size()), 0.0};
    return;
  }
  check_regular_file(path, "video or image");
  if (is_image(path)) {
    image_ = read_image(path, cv::IMREAD_COLOR);
    if (image_.empty()) fail_at(path, 0, "cannot decode the image");
    info_ = {image_.cols, image_.rows, 1, 0.0};
    return;
  }
  try {
    capture_.open(path.string(), cv::CAP_FFMPEG);
  } catch (const cv::Exception&) {
    capture_.release();
  }
  if (!capture_.isOpened()) fail_at(path, 0, "cannot open as a video or image (not a video file, or an unsupported codec)");
  info_.width = static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_WIDTH));
  info_.height = static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_HEIGHT));
  info_.frame_count = static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_COUNT));
  info_.fps = capture_.get(cv::CAP_PROP_FPS);
  if (info_.width <= 0 || info_.height <= 0) fail_at(path, 0, "the video reports no frame size");
}

cv::Mat read_image(const std::filesystem::path& path, int flags, std::string_view what) {
  check_regular_file(path, what);
  return cv::imread(path.string(), flags);
}

bool VideoReader::next_damaged() {
  // Opened at the first frame, not for probe_video's look at the size.
  if (!damage_opened_) {
    damage_ = DamageCheck::open(path_);
    damage_opened_ = true;
  }
  return damage_ && damage_->next_damaged();
}

bool VideoReader::read(cv::Mat& frame) {
  damaged_ = false;
  if (!files_.empty()) {
    if (next_ >= static_cast<int>(files_.size())) return false;
    frame = read_image(files_[next_], cv::IMREAD_COLOR);
    if (frame.empty()) fail_at(files_[next_], 0, fmt::format("frame {}: cannot decode the image", next_));
    if (frame.cols != info_.width || frame.rows != info_.height)
      fail_at(files_[next_], 0, fmt::format("frame {}: {}x{} but the sequence is {}x{}", next_, frame.cols, frame.rows,
                                            info_.width, info_.height));
  } else if (!image_.empty()) {
    if (next_ > 0) return false;
    frame = image_.clone();
  } else if (corrupt_ahead_ > 0) {
    --corrupt_ahead_;
    frame.release();
  } else if (!ahead_.empty()) {
    frame = std::move(ahead_);
    ahead_.release();
    damaged_ = ahead_damaged_;
  } else if (capture_.read(frame) && !frame.empty()) {
    damaged_ = next_damaged();
  } else {
    // FFmpeg drops a packet it cannot decode and goes on with the next one, so a failure before
    // the container's frame count is a corrupt frame when a later frame decodes, and the file is
    // cut short when none of the next kMaxCorruptRun does.
    constexpr int kMaxCorruptRun = 64;
    int failed = 1;
    while (next_ + failed < info_.frame_count && failed < kMaxCorruptRun && !(capture_.read(ahead_) && !ahead_.empty()))
      ++failed;
    if (ahead_.empty()) return false;
    ahead_damaged_ = next_damaged();
    corrupt_ahead_ = failed - 1;
    frame.release();
  }
  if (damaged_) frame.release();   // a corrupt frame, as one that does not decode at all
  ++next_;
  return true;
}

VideoInfo probe_video(const std::filesystem::path& path) { return VideoReader(path).info(); }

cv::Mat read_video_frame(const std::filesystem::path& path, int index) {
  VideoReader reader(path);
  const int count = reader.info().frame_count;
  if (index < 0 || (count > 0 && index >= count))
    fail_at(path, 0, fmt::format("frame {} out of range: the file has {} frame{}", index, count, count == 1 ? "" : "s"));
  // Decoding forward is exact on every codec; container seeks can land on a neighbouring frame.
  cv::Mat frame;
  while (reader.next_index() <= index)
    if (!reader.read(frame))
      fail_at(path, 0, fmt::format("frame {} out of range: decoding stopped after {} frames", index, reader.next_index()));
  if (frame.empty())
    fail_at(path, 0, fmt::format("frame {}: {} (a corrupt frame)", index, reader.damaged() ? "decoded with errors" : "cannot decode"));
  return frame;
}

std::vector<int> frame_indices(const FrameRange& range, int count, std::string_view where) {
  const int stop = range.stop < 0 ? count : range.stop;
  if (stop > count)
    throw Error(fmt::format("{}: --frames runs to {} but there are only {} frames", where, stop, count));
  std::vector<int> out;
  for (int k = range.start; k < stop; k += range.step) out.push_back(k);
  if (out.empty()) throw Error(fmt::format("{}: --frames selects no frame of {}", where, count));
  return out;
}

MultiViewReader::MultiViewReader(const std::vector<std::filesystem::path>& sources, FrameRange range, bool keep_corrupt)
    : range_(range), keep_corrupt_(keep_corrupt) {
  if (sources.empty()) throw Error("frames: no video given");
  if (range.start < 0 || range.step < 1 || (range.stop >= 0 && range.stop < range.start))
    throw Error(fmt::format("frames: bad range {}", range.to_string()));
  readers_.reserve(sources.size());
  for (const auto& source : sources) readers_.emplace_back(source);
}

bool MultiViewReader::read(std::vector<cv::Mat>& frames, int& index) {
  frames.resize(readers_.size());
  while (!done_) {
    const int next = readers_.front().next_index();
    if (range_.stop >= 0 && next >= range_.stop) break;
    int ended = 0;
    for (auto& reader : readers_) ended += reader.read(frames[&reader - readers_.data()]) ? 0 : 1;
    if (ended > 0) {
      // The end of a source clips the range (as a Python slice does), unless decoding stopped
      // before the frame count the container reports: a truncated or corrupt file.
      for (auto& reader : readers_) {
        const int count = reader.info().frame_count;
        if (count > 0 && reader.next_index() == next && next < count)
          fail_at(reader.path(), 0,
                  fmt::format("frame {}: cannot decode (truncated or corrupt video; {} frames read{})", next, next,
                              count > 0 ? fmt::format(", the file reports {}", count) : std::string()));
      }
      break;
    }
    if (range_.contains(next)) {
      for (std::size_t v = 0; v < frames.size() && !keep_corrupt_; ++v)
        if (frames[v].empty())
          fail_at(readers_[v].path(), 0,
                  fmt::format("frame {}: {}", next,
                              readers_[v].damaged() ? "decoded with errors (a corrupt frame; FFmpeg concealed the damage)"
                                                    : "cannot decode (a corrupt frame; later frames decode)"));
      index = next;
      return true;
    }
  }
  done_ = true;
  return false;
}

}  // namespace hypotrack
