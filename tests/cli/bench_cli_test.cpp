// `hypotrack bench --json` on a tiny sweep: the report has the documented shape and ratios.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "cli/cli_fixture.hpp"

namespace {

class BenchCli : public hypotrack::cli_test::CliTest {};

TEST_F(BenchCli, TinySweepReportsEveryBackendAndConfiguration) {
  const auto plot = dir_ / "bench.png";
  // Every backend, Vulkan included (lavapipe here): bench cross-checks their scores in the run.
  auto [rc, out, err] = run("bench --width 48 --height 36 --batch 4 40 --views 1 2 --backend vulkan embree naive "
                            "--repeat 1 --json --plot " + plot.string() + " --out " + quoted(dir_ / "report.json"));
  ASSERT_EQ(rc, 0) << err;
  const auto report = nlohmann::json::parse(out);
  ASSERT_TRUE(report.contains("machine"));
  const auto& results = report["results"];
  ASSERT_EQ(results.size(), 2u * 2u * 3u);  // batches × views × backends
  for (const auto& r : results) {
    for (const char* key : {"backend", "device", "width", "height", "views", "batch", "hyp_per_s", "stage_ms",
                            "peak_mem_mb", "speedup_vs_naive"})
      EXPECT_TRUE(r.contains(key)) << key;
    EXPECT_EQ(r["width"], 48);
    EXPECT_GT(r["hyp_per_s"].get<double>(), 0);
    for (const char* stage : {"upload", "render", "reduce", "download"}) EXPECT_TRUE(r["stage_ms"].contains(stage));
    EXPECT_EQ(r["scores_match"], "vulkan");
    // The naive loop times at least 32 hypotheses (the whole batch when it is smaller).
    if (r["backend"] == "naive") {
      EXPECT_EQ(r["timed_hypotheses"].get<int>(), std::min(32, r["batch"].get<int>()));
    }
    // Embree's BVH beats testing every primitive at every pixel.
    if (r["backend"] == "embree" && r["batch"] == 40) {
      EXPECT_GT(r["speedup_vs_naive"].get<double>(), 1.0);
    }
  }
  EXPECT_TRUE(std::filesystem::exists(plot));
  // A saved report re-plots without measuring.
  const auto replot = run_json("bench --replot " + quoted(dir_ / "report.json") + " --plot " +
                               quoted(dir_ / "again.png") + " --json");
  EXPECT_EQ(replot["results"], 12);
  EXPECT_TRUE(std::filesystem::exists(dir_ / "again.png"));
}

TEST_F(BenchCli, BadArgumentsFailWithOneLine) {
  expect_failure("bench --backend warp --batch 4");
  expect_failure("bench --width 160 --batch 4");
  expect_failure("bench --batch 0");
  expect_failure("bench --naive-hypotheses 8 --batch 4");
  // A named Vulkan device that does not exist is an error, not a silent Embree run.
  expect_failure("bench --backend vulkan --device nosuch --batch 4 --width 48 --height 36");
}

}  // namespace
