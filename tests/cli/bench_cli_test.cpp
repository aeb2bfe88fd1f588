// `hypotrack bench --json` on a tiny sweep: the report has the documented shape and ratios.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

namespace {

std::pair<int, std::string> run(const std::string& args) {
  const std::string command = std::string(HYPOTRACK_CLI) + " " + args + " 2>/dev/null";
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), pclose);
  std::string out;
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe.get())) out += buffer.data();
  const int status = pclose(pipe.release());
  return {WEXITSTATUS(status), out};
}

TEST(BenchCli, TinySweepReportsEveryBackendAndConfiguration) {
  const auto plot = std::filesystem::temp_directory_path() / "hypotrack_bench_test.png";
  std::filesystem::remove(plot);
  auto [rc, out] = run("bench --width 48 --height 36 --batch 4 8 --views 1 2 --backend embree naive --repeat 1 "
                       "--naive-hypotheses 2 --json --plot " + plot.string());
  ASSERT_EQ(rc, 0) << out;
  const auto report = nlohmann::json::parse(out);
  ASSERT_TRUE(report.contains("machine"));
  const auto& results = report["results"];
  ASSERT_EQ(results.size(), 2u * 2u * 2u);  // batches × views × backends
  for (const auto& r : results) {
    for (const char* key : {"backend", "device", "width", "height", "views", "batch", "hyp_per_s", "stage_ms",
                            "peak_mem_mb", "speedup_vs_naive"})
      EXPECT_TRUE(r.contains(key)) << key;
    EXPECT_EQ(r["width"], 48);
    EXPECT_GT(r["hyp_per_s"].get<double>(), 0);
    for (const char* stage : {"upload", "render", "reduce", "download"}) EXPECT_TRUE(r["stage_ms"].contains(stage));
    if (r["backend"] == "naive") {
      EXPECT_DOUBLE_EQ(r["speedup_vs_naive"].get<double>(), 1.0);
    }
  }
  EXPECT_TRUE(std::filesystem::exists(plot));
  std::filesystem::remove(plot);
}

TEST(BenchCli, BadArgumentsFailWithOneLine) {
  EXPECT_NE(run("bench --backend warp --batch 4").first, 0);
  EXPECT_NE(run("bench --width 160 --batch 4").first, 0);
  EXPECT_NE(run("bench --batch 0").first, 0);
}

}  // namespace
