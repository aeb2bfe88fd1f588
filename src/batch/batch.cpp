#include "hypotrack/batch/batch.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fmt/format.h>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <sys/resource.h>
#include <thread>
#include <ctime>
#include <unistd.h>

#include "hypotrack/batch/checkpoint.hpp"
#include "hypotrack/batch/lock.hpp"
#include "hypotrack/batch/report.hpp"
#include "hypotrack/track/track_output.hpp"
#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/temp_folder.hpp"

namespace hypotrack::batch {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// CPU time of the calling thread (user and system): what a step costs, whatever else the machine runs.
double thread_cpu_s() {
  timespec t{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// CPU time of the whole process (every thread: the tracker's TBB and OpenCV workers too).
double process_cpu_s() {
  rusage usage{};
  ::getrusage(RUSAGE_SELF, &usage);
  const auto s = [](const timeval& t) { return double(t.tv_sec) + 1e-6 * double(t.tv_usec); };
  return s(usage.ru_utime) + s(usage.ru_stime);
}

std::string duration_text(double s) {
  if (!(s >= 0) || s > 1e7) return "?";
  const auto total = static_cast<long>(s + 0.5);
  return total >= 3600 ? fmt::format("{}h{:02}m", total / 3600, total / 60 % 60) : fmt::format("{}m{:02}s", total / 60, total % 60);
}

// XXH3-128 of every output file's content, by relative path.
nlohmann::json output_file_digests(const fs::path& dir) {
  auto out = nlohmann::json::object();
  std::vector<char> buffer(1 << 18);
  const auto files = snapshot_files(dir);
  for (const auto& [name, size] : files.items()) {
    std::ifstream in(dir / name, std::ios::binary);
    if (!in) fail_at(dir / name, 0, "cannot read");
    Xxh128 one;
    while (in.read(buffer.data(), static_cast<std::streamsize>(buffer.size())) || in.gcount() > 0)
      one.update(buffer.data(), static_cast<std::size_t>(in.gcount()));
    out[name] = one.hex();
  }
  return out;
}

// XXH3-128 over every output file's relative path and digest, in path order (a JSON object's
// order): two runs agree on it exactly when their outputs are byte-identical.
std::string outputs_digest(const nlohmann::json& file_digests) {
  Xxh128 all;
  for (const auto& [name, digest] : file_digests.items()) all.update(name + '\0' + digest.get<std::string>() + '\n');
  return all.hex();
}

// How a finished sequence's folder differs from the digests its result recorded ("motion.bvh is
// missing, frames.jsonl was changed"); empty when it is as it was finished. A result from before
// the per-file digests has only the whole digest to compare.
std::string changed_outputs(const fs::path& dir, const nlohmann::json& done) {
  const auto now = output_file_digests(dir);
  const auto recorded = done.find("output_files");
  if (recorded == done.end() || !recorded->is_object())
    return outputs_digest(now) == done.value("outputs_digest", "") ? "" : "its outputs differ from their digest";
  std::vector<std::string> changes;
  for (const auto& [name, digest] : recorded->items())
    if (!now.contains(name)) changes.push_back(name + " is missing");
    else if (now[name] != digest) changes.push_back(name + " was changed");
  for (const auto& [name, digest] : now.items())
    if (!recorded->contains(name)) changes.push_back(name + " was added");
  std::string out;
  for (const auto& c : changes) out += (out.empty() ? "" : ", ") + c;
  return out;
}

// Whole-batch progress: sequences done, frames/s, ETA from the fraction of the shard done.
class Progress {
public:
  Progress(std::size_t sequences, bool enabled) : sequences_(sequences), enabled_(enabled) {}

  void frame(const std::string& name, int frame, int total) {
    const std::lock_guard lock(mutex_);
    ++frames_;
    fraction_[name] = total > 0 ? std::min(1.0, double(frame + 1) / total) : 0.0;
    if (seconds_since(last_) >= 1.0) print(fmt::format("{} frame {}/{}", name, frame + 1, total > 0 ? std::to_string(total) : "?"));
  }
  void finished(const std::string& name, const std::string& how) {
    const std::lock_guard lock(mutex_);
    fraction_.erase(name);
    ++done_;
    print(name + " " + how);
  }

private:
  void print(const std::string& what) {
    last_ = Clock::now();
    if (!enabled_) return;
    const double elapsed = seconds_since(start_);
    double fraction = double(done_);
    for (const auto& [n, f] : fraction_) fraction += f;
    fraction /= double(std::max<std::size_t>(sequences_, 1));
    const double eta = fraction > 0 ? elapsed / fraction - elapsed : -1;
    std::cerr << fmt::format("batch: {}/{} sequences, {}, {:.1f} frames/s, ETA {}\n", done_, sequences_, what,
                             elapsed > 0 ? double(frames_) / elapsed : 0.0, done_ == sequences_ ? "0m00s" : duration_text(eta));
  }

  std::mutex mutex_;
  const std::size_t sequences_;
  const bool enabled_;
  std::size_t done_ = 0;
  long frames_ = 0;
  std::map<std::string, double> fraction_;
  const Clock::time_point start_ = Clock::now();
  Clock::time_point last_ = Clock::time_point{};
};

class Sink final : public CheckpointSink {
public:
  Sink(const BatchOptions& options, CheckpointStore& store, const fs::path& work, std::string fingerprint, Progress& progress,
       const std::string& name, nlohmann::json intervals)
      : options_(options), store_(store), work_(work), fingerprint_(std::move(fingerprint)), progress_(progress), name_(name),
        intervals_(std::move(intervals)) {}

  bool due() const override {
    return interval_frames_ >= options_.checkpoint_every && seconds_since(interval_start_) >= options_.checkpoint_seconds;
  }

  void save(int next_frame, const std::function<CheckpointState()>& state) override {
    const auto t0 = Clock::now();
    const double cpu0 = thread_cpu_s();
    close_interval();
    nlohmann::json envelope = {{"fingerprint", fingerprint_},
                               {"next_frame", next_frame},
                               {"files", snapshot_files(work_)},
                               {"intervals", intervals_}};
    CheckpointState made = state();
    envelope["state"] = std::move(made.json);
    const auto bytes = store_.write(std::move(envelope), made.blobs);
    const double s = seconds_since(t0);
    checkpoint_s_ += s;
    checkpoint_s_max_ = std::max(checkpoint_s_max_, s);
    const double cpu = thread_cpu_s() - cpu0;
    checkpoint_cpu_s_ += cpu;
    checkpoint_cpu_s_max_ = std::max(checkpoint_cpu_s_max_, cpu);
    checkpoint_bytes_max_ = std::max(checkpoint_bytes_max_, bytes);
    ++checkpoints_;
    interval_start_ = Clock::now();
  }

  void frame_done(int frame, int total, int, long long) override {
    if (rss_after_first_mib_ < 0) rss_after_first_mib_ = current_rss_mib();
    ++interval_frames_;
    progress_.frame(name_, frame, total);
  }

  // [frames, seconds, RSS MiB at its end] per stretch between checkpoints, over the whole
  // sequence (a resumed run starts with the stretches before its checkpoint): the timing and
  // memory plots.
  const nlohmann::json& intervals() {
    close_interval();
    return intervals_;
  }

  double checkpoint_s_ = 0, checkpoint_s_max_ = 0, checkpoint_cpu_s_ = 0, checkpoint_cpu_s_max_ = 0;
  std::uintmax_t checkpoint_bytes_max_ = 0;
  int checkpoints_ = 0;
  double rss_after_first_mib_ = -1;   // after this run's first frame

private:
  void close_interval() {
    if (interval_frames_ > 0) intervals_.push_back({interval_frames_, seconds_since(interval_start_), current_rss_mib()});
    interval_frames_ = 0;
    interval_start_ = Clock::now();
  }

  const BatchOptions& options_;
  CheckpointStore& store_;
  const fs::path& work_;
  const std::string fingerprint_;
  Progress& progress_;
  const std::string& name_;
  nlohmann::json intervals_;
  int interval_frames_ = 0;
  Clock::time_point interval_start_ = Clock::now();
};

struct Context {
  const Manifest& manifest;
  const BatchOptions& options;
  const SequenceRunner& runner;
  Progress& progress;
  std::string lock_note;   // who holds a lock, besides pid, host and time
};

// One sequence, start to finish: skip it when finished with the same inputs, resume it from
// its newest usable checkpoint, or start it afresh; never throws.
nlohmann::json run_sequence(const Context& ctx, std::size_t index) {
  SequenceSpec spec = ctx.manifest.sequences[index];
  const auto state_dir = ctx.options.out / ".batch" / spec.name;
  const auto work = state_dir / "work";
  const auto final_dir = ctx.options.out / spec.name;
  const auto result_file = state_dir / "result.json";
  nlohmann::json record = {{"index", index}, {"name", spec.name}};
  const auto t0 = Clock::now();
  const double cpu0 = thread_cpu_s();
  try {
    const auto fingerprint = sequence_fingerprint(spec, ctx.options.runner_id);
    const double fingerprint_s = seconds_since(t0), fingerprint_cpu_s = thread_cpu_s() - cpu0;
    record["fingerprint"] = fingerprint;
    create_output_folder(state_dir);
    // One process at a time per sequence, whatever the shards (a run with another shard count
    // on the same folder); a busy sequence fails in this run with who holds it.
    const LockFile lock(state_dir / "lock", ctx.lock_note);
    remove_stale_temporaries(state_dir);
    std::vector<std::string> notes;
    std::string why;
    if (const auto body = read_checksummed(result_file, why)) {
      auto done = nlohmann::json::parse(*body);
      if (done["fingerprint"] == fingerprint) {
        if (!fs::exists(final_dir) && fs::exists(work)) fs::rename(work, final_dir);   // killed between the two
        const std::string changed =
            fs::exists(final_dir) ? changed_outputs(final_dir, done) : "its finished outputs are missing";
        if (changed.empty()) {
          done.erase("output_files");
          done["skipped"] = true;
          ctx.progress.finished(spec.name, "already done");
          return done;
        }
        notes.push_back(changed + "; tracked again");
        std::cerr << fmt::format("batch: {}: {}; tracking it again\n", spec.name, changed);
      }
      fs::remove(result_file);
    }
    fs::remove_all(final_dir);   // stale: other inputs, altered, or not known to be complete
    CheckpointStore store(state_dir);
    const auto resume = store.newest_usable(
        [&](const nlohmann::json& envelope, std::string& reason) { return resumable(envelope, fingerprint, work, reason); },
        notes);
    if (!resume) {
      store.clear();
      fs::remove_all(work);
    }
    create_output_folder(work);
    spec.out_dir = work;
    Sink sink(ctx.options, store, work, fingerprint, ctx.progress, spec.name,
              resume ? resume->envelope["intervals"] : nlohmann::json::array());
    std::optional<Checkpoint> from;
    if (resume) {
      from = Checkpoint{resume->envelope["next_frame"].get<int>(), resume->envelope["state"]};
      notes.push_back(fmt::format("resumed at frame {} from {}", from->next_frame, resume->file.filename().string()));
    }
    record["notes"] = notes;
    record["resumed_from"] = from ? nlohmann::json(from->next_frame) : nlohmann::json(nullptr);
    const auto t_track = Clock::now();
    const double track_cpu0 = process_cpu_s();
    const auto outcome = ctx.runner(spec, from, sink);
    const double track_s = seconds_since(t_track) - sink.checkpoint_s_;
    const double track_cpu_s = process_cpu_s() - track_cpu0 - sink.checkpoint_cpu_s_;
    const auto t_digest = Clock::now();
    const double digest_cpu0 = thread_cpu_s();
    const auto file_digests = output_file_digests(work);
    record["outputs_digest"] = outputs_digest(file_digests);
    const double digest_s = seconds_since(t_digest), digest_cpu_s = thread_cpu_s() - digest_cpu0;
    record["status"] = "done";
    record["skipped"] = false;
    record["frames"] = outcome.frames;
    if (!outcome.error.is_null()) record["error"] = outcome.error;
    if (!outcome.error_mm.empty()) record["error_mm"] = outcome.error_mm;
    // This process's: with --jobs > 1 the sequences tracked at once share it.
    record["memory"] = {{"rss_after_first_frame_mib", sink.rss_after_first_mib_}, {"rss_at_end_mib", current_rss_mib()}, {"peak_rss_mib", peak_rss_mib()}};
    const double overhead_s = fingerprint_s + sink.checkpoint_s_ + digest_s;
    const double overhead_cpu_s = fingerprint_cpu_s + sink.checkpoint_cpu_s_ + digest_cpu_s;
    record["timing"] = {{"track_s", track_s},
                        {"track_cpu_s", track_cpu_s},
                        {"fingerprint_s", fingerprint_s},
                        {"digest_s", digest_s},
                        {"overhead_cpu_s", overhead_cpu_s},
                        // CPU against CPU: what a loaded machine's scheduling does not change
                        // (with --jobs above 1 the process's CPU is shared by the sequences at once).
                        {"overhead_cpu_fraction", track_cpu_s > 0 ? overhead_cpu_s / track_cpu_s : 0.0},
                        {"checkpoints", sink.checkpoints_},
                        {"checkpoint_ms_max", sink.checkpoint_s_max_ * 1e3},
                        {"checkpoint_cpu_ms_max", sink.checkpoint_cpu_s_max_ * 1e3},
                        {"checkpoint_bytes_max", sink.checkpoint_bytes_max_},
                        {"checkpoint_ms_mean", sink.checkpoints_ ? sink.checkpoint_s_ * 1e3 / sink.checkpoints_ : 0.0},
                        {"overhead_fraction", track_s > 0 ? overhead_s / track_s : 0.0},
                        {"intervals", sink.intervals()}};
    // Result first, then the rename: a kill between the two is finished by the next run. The
    // per-file digests stay in result.json, for the next run to check the outputs against.
    record["output_files"] = file_digests;
    write_checksummed(result_file, record.dump());
    record.erase("output_files");
    fs::rename(work, final_dir);
    store.clear();
    ctx.progress.finished(spec.name, fmt::format("done ({} frames)", outcome.frames));
  } catch (const std::exception& e) {
    record["status"] = "failed";
    record["skipped"] = false;
    record["reason"] = e.what();
    record.erase("timing");
    ctx.progress.finished(spec.name, std::string("FAILED: ") + e.what());
  }
  return record;
}

}  // namespace

Shard parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  try {
    if (slash != std::string::npos) {
      std::size_t a = 0, b = 0;
      const Shard s{std::stoi(text.substr(0, slash), &a), std::stoi(text.substr(slash + 1), &b)};
      if (a == slash && b == text.size() - slash - 1 && s.count >= 1 && s.index >= 0 && s.index < s.count) return s;
    }
  } catch (const std::exception&) {
  }
  throw Error(fmt::format("--shard '{}': expected i/n with 0 <= i < n", text));
}

std::optional<Shard> shard_from_environment() {
  const char* id = std::getenv("SLURM_ARRAY_TASK_ID");
  const char* count = std::getenv("SLURM_ARRAY_TASK_COUNT");
  if (!id || !count) return std::nullopt;
  const char* min = std::getenv("SLURM_ARRAY_TASK_MIN");
  const int index = std::atoi(id) - (min ? std::atoi(min) : 0);
  return parse_shard(fmt::format("{}/{}", index, count));
}

std::vector<std::size_t> shard_sequences(std::size_t sequences, const Shard& shard) {
  std::vector<std::size_t> out;
  for (std::size_t i = static_cast<std::size_t>(shard.index); i < sequences; i += static_cast<std::size_t>(shard.count)) out.push_back(i);
  return out;
}

void BatchOptions::validate() const {
  if (out.empty()) throw Error("batch options: out is empty");
  if (shard.count < 1 || shard.index < 0 || shard.index >= shard.count)
    throw Error(fmt::format("batch options: shard {}/{} is not 0 <= i < n", shard.index, shard.count));
  if (jobs < 1) throw Error(fmt::format("batch options: jobs {} must be at least 1", jobs));
  if (checkpoint_every < 1) throw Error(fmt::format("batch options: checkpoint_every {} must be at least 1", checkpoint_every));
  if (!(checkpoint_seconds >= 0) || !std::isfinite(checkpoint_seconds))
    throw Error(fmt::format("batch options: checkpoint_seconds {} must be a number of seconds, 0 or more", checkpoint_seconds));
  if (runner_id.empty()) throw Error("batch options: runner_id is empty");
}

nlohmann::json run_batch(const Manifest& manifest, const BatchOptions& options, const SequenceRunner& runner) {
  options.validate();
  const auto t0 = Clock::now();
  std::error_code ec;
  fs::create_directories(options.out / ".batch", ec);
  if (ec) fail_at(options.out, 0, "cannot create the output folder: " + ec.message());
  // One run per shard at a time: a second one refuses, naming the first. Shards of one count
  // run side by side on their disjoint sequences (each sequence is locked too).
  const std::string note = fmt::format("hypotrack batch, shard {}/{}", options.shard.index, options.shard.count);
  std::optional<LockFile> lock;
  try {
    lock.emplace(options.out / ".batch" / fmt::format("lock-{}-of-{}", options.shard.index, options.shard.count), note);
  } catch (const LockBusy& e) {
    throw Error(fmt::format("{}: another batch run is writing this folder: {}", options.out.string(), e.holder()));
  }
  remove_stale_temporaries(options.out);
  const auto mine = shard_sequences(manifest.sequences.size(), options.shard);
  Progress progress(mine.size(), options.progress);
  const Context ctx{manifest, options, runner, progress, note};
  std::vector<nlohmann::json> records(mine.size());
  std::atomic<std::size_t> next{0};
  const auto worker = [&] {
    for (std::size_t k; (k = next++) < mine.size();) records[k] = run_sequence(ctx, mine[k]);
  };
  std::vector<std::thread> threads;
  for (int j = 1; j < std::min<int>(options.jobs, static_cast<int>(mine.size())); ++j) threads.emplace_back(worker);
  worker();
  for (auto& t : threads) t.join();
  fault_point("before-summary");

  long frames = 0;
  for (const auto& r : records)
    if (r.value("status", "") == "done" && !r.value("skipped", false)) frames += r.value("frames", 0);
  const double wall_s = seconds_since(t0);
  nlohmann::json summary = {{"manifest", manifest.path.string()},
                            {"runner", options.runner_id},
                            {"shard", {{"index", options.shard.index}, {"count", options.shard.count}}},
                            {"sequences", records},
                            {"frames_tracked", frames},
                            {"wall_s", wall_s},
                            {"frames_per_s", wall_s > 0 ? double(frames) / wall_s : 0.0},
                            {"peak_rss_mib", peak_rss_mib()}};
  write_file_atomic(options.out / fmt::format("summary-{}-of-{}.json", options.shard.index, options.shard.count),
                    [&](std::ostream& out) { out << summary.dump(2) << '\n'; });
  if (options.shard.count == 1) write_report(options.out, combine_summaries({summary}));
  return summary;
}

}  // namespace hypotrack::batch
