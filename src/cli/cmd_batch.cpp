// hypotrack batch: many sequences from a manifest, resumable, sharded (Slurm arrays); `batch
// report` merges shard summaries, `batch slurm` writes (and submits) the sbatch array script.
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fmt/format.h>
#include <iostream>
#include <malloc.h>
#include <memory>
#include <opencv2/core/utility.hpp>
#include <optional>
#include <string>
#include <tbb/global_control.h>
#include <unistd.h>

#include "cli/command.hpp"
#include "hypotrack/batch/batch.hpp"
#include "hypotrack/batch/checkpoint.hpp"
#include "hypotrack/batch/report.hpp"
#include "hypotrack/batch/track_runner.hpp"
#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/limits.hpp"

namespace hypotrack::cli {
namespace {
namespace fs = std::filesystem;

// Exit status: the number of failed sequences, capped so it never wraps to 0.
constexpr int k_max_exit = 100;

// SLURM_CPUS_PER_TASK (or --threads) caps every thread pool: TBB (Embree), lavapipe's
// LP_NUM_THREADS (read when the Vulkan device is created, so set before) and OpenCV's.
// More threads than max_threads() only thrash (and TBB's allocator fails at 100,000).
std::unique_ptr<tbb::global_control> limit_threads(int threads) {
  if (threads < 0) throw Error(fmt::format("--threads {}: must be at least 1 (or left out: all)", threads));
  check_threads("--threads", threads);
  if (threads <= 0) {
    const char* slurm = std::getenv("SLURM_CPUS_PER_TASK");
    threads = slurm ? std::atoi(slurm) : 0;
    check_threads("SLURM_CPUS_PER_TASK", threads);
  }
  if (threads <= 0) return nullptr;
  ::setenv("LP_NUM_THREADS", std::to_string(threads).c_str(), 0);
  cv::setNumThreads(threads);
  return std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
}

// Keeps freed megabyte buffers in the heap for the next checkpoint instead of returning them to
// the kernel: each checkpoint's few MB of background models then reuse mapped pages. On this
// project's VM a page fault costs ~15 us, so fresh pages made a 4-view 320x240 checkpoint take
// ~25 ms more CPU (docs/batch.md). The price: up to TRIM bytes of freed heap stay resident.
void keep_checkpoint_buffers() {
  ::mallopt(M_MMAP_THRESHOLD, 32 << 20);    // glibc's largest; a view's model is ~2 MB at 320x240
  ::mallopt(M_TRIM_THRESHOLD, 256 << 20);
}

// A batch writes into its output folder over several runs (resuming), so the folder may exist,
// but only as a batch's: empty, or with the .batch state a run leaves. A folder of other files
// is refused, since batch replaces sequence folders in it.
void check_batch_folder(const fs::path& out) {
  std::error_code ec;
  if (!fs::exists(out, ec) || fs::is_directory(out / ".batch", ec)) return;
  if (!fs::is_directory(out, ec))
    fail_at(out, 0, "the output folder exists already and is not a folder; refusing to replace it");
  if (!fs::is_empty(out, ec))
    fail_at(out, 0, "the output folder exists already and holds files hypotrack batch did not write (no .batch/ in it); "
                    "refusing to write into it");
}

// What `batch` and `batch slurm` share: the manifest, the output folder and the checkpoint
// interval (the script passes it on to every array task).
struct RunArgs {
  std::string manifest, out;
  int checkpoint_every = 25;
  double checkpoint_seconds = 10;
};

void add_run_options(CLI::App& cmd, RunArgs& a, const std::string& out_help) {
  cmd.add_option("manifest", a.manifest, "batch manifest (YAML or JSON, docs/batch.md)");
  cmd.add_option("--out", a.out, out_help);
  cmd.add_option("--checkpoint-every", a.checkpoint_every, "checkpoint after at least this many frames (default 25)");
  cmd.add_option("--checkpoint-seconds", a.checkpoint_seconds,
                 "... and at least this many seconds since the last checkpoint (default 10; 0: frames alone)");
}

// The manifest, validated (with the track options) before anything runs or is written.
batch::Manifest checked_manifest(const RunArgs& a, const std::string& command) {
  if (a.manifest.empty())
    throw Error(fmt::format("{}: a MANIFEST is needed{}", command, command == "batch" ? " (or a subcommand: report, slurm)" : ""));
  if (a.out.empty()) throw Error(command + ": --out is needed");
  if (a.checkpoint_every < 1) throw Error(fmt::format("--checkpoint-every {}: must be at least 1", a.checkpoint_every));
  if (!(a.checkpoint_seconds >= 0) || !std::isfinite(a.checkpoint_seconds))
    throw Error(fmt::format("--checkpoint-seconds {}: must be 0 or more", a.checkpoint_seconds));
  auto manifest = batch::read_manifest(a.manifest);
  batch::resolve_track_options(manifest);
  return manifest;
}

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (const char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string summary_text(const nlohmann::json& summary) {
  std::string text;
  int failed = 0;
  for (const auto& r : summary["sequences"]) {
    if (r["status"] == "failed") {
      ++failed;
      text += fmt::format("  {:<24} FAILED  {}\n", r["name"].get<std::string>(), r["reason"].get<std::string>());
    } else {
      const auto& t = r["timing"];
      text += fmt::format("  {:<24} done    {} frames{}\n", r["name"].get<std::string>(), r["frames"].get<int>(),
                          r.value("skipped", false)
                              ? " (earlier run)"
                              : fmt::format(", {}; overhead {:.2f} % ({:.2f} % of the CPU)",
                                            t["checkpoints"] == 0 ? std::string("no checkpoint")
                                                                  : fmt::format("{} checkpoints, {:.1f} ms mean, {:.1f} ms max",
                                                                                t["checkpoints"].get<int>(),
                                                                                t["checkpoint_ms_mean"].get<double>(),
                                                                                t["checkpoint_ms_max"].get<double>()),
                                            100 * t["overhead_fraction"].get<double>(), 100 * t["overhead_cpu_fraction"].get<double>()));
    }
  }
  return fmt::format("batch {} shard {}/{}: {} sequences, {} failed, {} frames tracked in {:.1f} s, peak RSS {:.0f} MiB\n{}",
                     summary["manifest"].get<std::string>(), summary["shard"]["index"].get<int>(),
                     summary["shard"]["count"].get<int>(), summary["sequences"].size(), failed,
                     summary["frames_tracked"].get<long>(), summary["wall_s"].get<double>(),
                     summary["peak_rss_mib"].get<double>(), text);
}

void add_report(CLI::App& parent) {
  struct Options {
    std::vector<std::string> dirs;
    std::string out;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = parent.add_subcommand("report", "Merge the shard summaries in DIR... into one summary.json and report.html");
  cmd->add_option("dirs", o->dirs, "output folders of the shards (one shared folder or one each)")->required();
  cmd->add_option("--out", o->out, "where summary.json and report.html go (default: the first DIR)");
  cmd->add_flag("--json", o->json, "print the merged summary as one JSON object");
  cmd->callback([o] {
    const std::vector<fs::path> dirs(o->dirs.begin(), o->dirs.end());
    const auto merged = batch::merge_summary_files(dirs);
    const fs::path out = o->out.empty() ? dirs.front() : fs::path(o->out);
    check_batch_folder(out);   // its summary.json and report.html are replaced
    create_output_folder(out);
    batch::write_report(out, merged);
    emit(o->json, merged,
         fmt::format("{} shards merged: {} done, {} failed{}; wrote {} and {}", merged["shards"].get<int>(), merged["done"].get<int>(),
                     merged["failed"].get<int>(),
                     merged["missing_shards"].empty() ? "" : fmt::format(", missing shards {}", merged["missing_shards"].dump()),
                     (out / "summary.json").string(), (out / "report.html").string()));
  });
}

void add_slurm(CLI::App& parent) {
  struct Options {
    RunArgs run;
    std::string partition, time = "04:00:00";
    int cpus = 1, tasks = 0;
    bool submit = false, wait = false, json = false;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = parent.add_subcommand("slurm", "Write (and with --submit submit) an sbatch --array script for a manifest");
  add_run_options(*cmd, o->run, "the batch's output folder; the script goes to OUT/slurm/batch.sbatch");
  cmd->add_option("--partition", o->partition, "Slurm partition (default: the cluster's default)");
  cmd->add_option("--time", o->time, "time limit per array task (default 04:00:00)");
  cmd->add_option("--cpus", o->cpus, "CPUs per task; threads follow them (default 1)");
  cmd->add_option("--tasks", o->tasks, "array size (default: one task per sequence)");
  cmd->add_flag("--submit", o->submit, "submit the script with sbatch");
  cmd->add_flag("--wait", o->wait, "with --submit: wait for the whole array to finish (sbatch --wait)");
  cmd->add_flag("--json", o->json, "print one JSON object");
  cmd->callback([o] {
    const auto manifest = checked_manifest(o->run, "batch slurm");
    const int sequences = static_cast<int>(manifest.sequences.size());
    if (o->cpus < 1) throw Error(fmt::format("--cpus {}: must be at least 1", o->cpus));
    // The submitting machine's cores say nothing of the nodes', so a fixed limit (each task still
    // holds SLURM_CPUS_PER_TASK to its node's thread limit).
    check_limit("--cpus", o->cpus, kMaxCpusPerTask);
    if (o->tasks < 0) throw Error(fmt::format("--tasks {}: must be at least 1", o->tasks));
    if (o->wait && !o->submit) throw Error("--wait needs --submit");
    const int tasks = o->tasks == 0 ? sequences : std::min(o->tasks, sequences);
    const auto out = fs::absolute(o->run.out).lexically_normal();
    const auto self = fs::read_symlink("/proc/self/exe");
    check_batch_folder(out);
    create_output_folder(out / "slurm");
    create_output_folder(out / ".batch");   // the folder is the batch's from now on (its tasks check it)
    std::string script = fmt::format(
        "#!/bin/bash\n# Written by `hypotrack batch slurm` for {} ({} sequences in {} array tasks).\n"
        "# Requeued or preempted tasks resume from their checkpoints; finished sequences are skipped.\n"
        "#SBATCH --job-name=hypotrack-batch\n#SBATCH --array=0-{}\n#SBATCH --cpus-per-task={}\n#SBATCH --time={}\n",
        manifest.path.string(), sequences, tasks, tasks - 1, o->cpus, o->time);
    if (!o->partition.empty()) script += fmt::format("#SBATCH --partition={}\n", o->partition);
    script += fmt::format(
        "#SBATCH --output={}/slurm/%A_%a.out\n#SBATCH --open-mode=append\n#SBATCH --requeue\nset -eu\n"
        "export LP_NUM_THREADS=\"${{SLURM_CPUS_PER_TASK:-{}}}\"\n"
        "exec {} batch {} --out {} --checkpoint-every {} --checkpoint-seconds {}\n",
        out.string(), o->cpus, shell_quote(self.string()), shell_quote(manifest.path.string()), shell_quote(out.string()),
        o->run.checkpoint_every, o->run.checkpoint_seconds);
    const auto path = out / "slurm" / "batch.sbatch";
    write_file_atomic(path, [&](std::ostream& s) { s << script; });
    std::error_code ec;
    fs::permissions(path, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add, ec);
    if (ec) fail_at(path, 0, "cannot make the script executable: " + ec.message());
    nlohmann::json j = {{"script", path.string()}, {"tasks", tasks}, {"sequences", sequences}, {"submitted", o->submit}};
    std::string text = fmt::format("wrote {} ({} array tasks for {} sequences)", path.string(), tasks, sequences);
    if (o->submit) {
      const std::string command = fmt::format("sbatch {}{} 2>&1", o->wait ? "--wait " : "", shell_quote(path.string()));
      FILE* pipe = ::popen(command.c_str(), "r");
      if (!pipe) throw Error("cannot run sbatch");
      std::string reply;
      std::array<char, 512> buffer{};
      while (std::fgets(buffer.data(), buffer.size(), pipe)) reply += buffer.data();
      const int status = ::pclose(pipe);
      const auto at = reply.find("Submitted batch job ");
      if (at == std::string::npos)
        throw Error(fmt::format("sbatch {}: {}", path.string(), reply.empty() ? "no reply" : reply.substr(0, reply.find('\n'))));
      const long job = std::atol(reply.c_str() + at + 20);
      const int rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      j["job_id"] = job;
      if (o->wait) j["sbatch_exit"] = rc;
      text += fmt::format("\nsubmitted job {}{}", job, o->wait ? fmt::format(", finished with sbatch exit {}", rc) : "");
    }
    emit(o->json, j, text);
  });
}

const CommandRegistrar batch_registrar(120, [](CLI::App& app) {
  struct Options {
    RunArgs run;
    std::string shard;
    int jobs = 1, threads = 0;
    std::string fault;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("batch", "Many sequences from a manifest: resumable, sharded (Slurm arrays); report, slurm");
  cmd->require_subcommand(0, 1);
  add_run_options(*cmd, o->run, "output folder: <out>/<name>/ per sequence, summaries, report.html");
  cmd->add_option("--shard", o->shard, "i/n: run every n-th sequence from the i-th (default from SLURM_ARRAY_TASK_*, else 0/1)");
  cmd->add_option("--jobs", o->jobs, "sequences tracked at once (default 1)");
  cmd->add_option("--threads", o->threads, "threads per process (default SLURM_CPUS_PER_TASK, else all)");
  cmd->add_flag("--json", o->json, "print this run's summary as one JSON object");
  cmd->add_option("--fault", o->fault, "tests: kill (NAME:N) or stop (NAME:N:stop) at a fault point (batch/checkpoint.hpp)")
      ->group("");
  add_report(*cmd);
  add_slurm(*cmd);
  cmd->callback([cmd, o] {
    if (!cmd->get_subcommands().empty()) return;
    if (!o->fault.empty()) batch::set_fault(o->fault);
    batch::BatchOptions options;
    options.out = o->run.out;
    options.jobs = o->jobs;
    options.checkpoint_every = o->run.checkpoint_every;
    options.checkpoint_seconds = o->run.checkpoint_seconds;
    options.runner_id = batch::k_track_runner_id;
    if (!o->shard.empty()) {
      options.shard = batch::parse_shard(o->shard);
    } else if (const auto env = batch::shard_from_environment()) {
      options.shard = *env;
    }
    const auto manifest = checked_manifest(o->run, "batch");
    options.validate();
    check_threads("--jobs", o->jobs);
    check_batch_folder(o->run.out);
    const auto threads = limit_threads(o->threads);
    keep_checkpoint_buffers();
    const auto summary = batch::run_batch(manifest, options, batch::run_track_sequence);
    emit(o->json, summary, summary_text(summary));
    int failed = 0;
    for (const auto& r : summary["sequences"]) failed += r["status"] == "failed" ? 1 : 0;
    std::cout.flush();
    if (failed > 0) std::exit(std::min(failed, k_max_exit));
  });
});

}  // namespace
}  // namespace hypotrack::cli
