// scripts/gpu-check.sh as a user runs it, in its short mode on whatever Vulkan device there is
// (lavapipe here): one JSON with info, six strict verifies (three sizes x 1 and 4 views) and the
// bench sweep with the backends' scores cross-checked, plus the plot.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "cli/cli_fixture.hpp"

namespace {

class GpuCheck : public hypotrack::cli_test::CliTest {};

TEST_F(GpuCheck, ShortModeWritesOneJsonWithEveryCheck) {
  const auto info = run_json("info --json");
  if (!info["vulkan"]["available"].get<bool>() || info["vulkan"]["chosen"] == "") GTEST_SKIP() << "no Vulkan device";
  const std::filesystem::path script = std::filesystem::path(HYPOTRACK_DATA_DIR).parent_path() / "scripts" / "gpu-check.sh";
  const auto out = dir_ / "gpu-check";
  const std::string command = "HYPOTRACK='" + std::string(HYPOTRACK_CLI) + "' bash '" + script.string() +
                              "' --short --no-build --out '" + out.string() + "' > '" + (dir_ / "log.txt").string() +
                              "' 2>&1";
  const int status = std::system(command.c_str());
  const std::string log = hypotrack::cli_test::slurp(dir_ / "log.txt");
  ASSERT_EQ(WEXITSTATUS(status), 0) << log;
  ASSERT_TRUE(std::filesystem::exists(out / "gpu-check.json")) << log;
  EXPECT_TRUE(std::filesystem::exists(out / "bench.png"));
  EXPECT_FALSE(std::filesystem::exists(out.string() + ".tmp"));
  const auto j = nlohmann::json::parse(hypotrack::cli_test::slurp(out / "gpu-check.json"));
  EXPECT_TRUE(j["short"].get<bool>());
  EXPECT_TRUE(j["passed"].get<bool>());
  EXPECT_EQ(j["info"]["vulkan"]["chosen"], info["vulkan"]["chosen"]);
  ASSERT_EQ(j["verify"].size(), 6u);
  for (const auto& v : j["verify"]) {
    EXPECT_EQ(v["rule"], "strict") << v;
    EXPECT_EQ(v["path"], "both") << v;
    EXPECT_TRUE(v["meets_targets"].get<bool>()) << v;
  }
  const auto& results = j["bench"]["results"];
  ASSERT_EQ(results.size(), 2u * 2u * 3u);   // batches x views x backends
  for (const auto& r : results) {
    EXPECT_EQ(r["scores_match"], "vulkan") << r;
    if (r["backend"] == "vulkan") {
      EXPECT_TRUE(r.contains("kernel")) << r;
      EXPECT_LE(r["kernel"]["shared_bytes"].get<long>(), r["kernel"]["shared_limit"].get<long>()) << r;
    }
  }
}

}  // namespace
