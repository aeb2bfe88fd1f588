// `hypotrack calib ...` run as a user would: the real binary, JSON on stdout, one-line errors.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <unistd.h>

#include "cli/cli_fixture.hpp"
#include "hypotrack/io/calibration.hpp"

namespace hypotrack {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using cli_test::slurp;

const fs::path kQca = fs::path(HYPOTRACK_DATA_DIR) / "calib/pose2sim_Calib.qca.txt";
const fs::path kYaml = fs::path(HYPOTRACK_DATA_DIR) / "calib/pose2sim.yaml";

class CalibCli : public cli_test::CliTest {
protected:
  static std::string q(const fs::path& p) { return quoted(p); }
};

TEST_F(CalibCli, ImportPrintsTheCamerasAndWritesYaml) {
  const fs::path out = dir_ / "out.yaml";
  const cli_test::CliResult r = run("calib import " + q(kQca) + " " + q(out) + " --json");
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["cameras"], 4);
  ASSERT_EQ(j["views"].size(), 4u);
  EXPECT_EQ(j["views"][0]["name"], "cam01");
  EXPECT_EQ(j["views"][0]["width"], 1088);
  EXPECT_EQ(j["views"][0]["height"], 1920);
  EXPECT_NEAR(j["views"][0]["fx"].get<double>(), 107599.671875 / 64, 1e-9);
  EXPECT_NEAR(j["views"][0]["cx"].get<double>(), 34110.316406 / 64, 1e-9);  // as in the file: OpenCV convention
  EXPECT_NEAR(j["views"][0]["centre"][1].get<double>(), 1.8965, 1e-3);       // the lab's z (height) is Y
  const auto cams = read_calibration(out);
  ASSERT_EQ(cams.size(), 4u);
  EXPECT_EQ(cams[3].name, "cam04");

  const cli_test::CliResult info = run("calib info " + q(out) + " --json");
  ASSERT_EQ(info.rc, 0) << info.err;
  const auto k = nlohmann::json::parse(info.out);
  EXPECT_EQ(k["cameras"], 4);
  EXPECT_EQ(k["views"], j["views"]);
  const cli_test::CliResult text = run("calib info " + q(out));
  EXPECT_THAT(text.out, HasSubstr("4 cameras"));
  EXPECT_THAT(text.out, HasSubstr("cam03      1088x1920 pinhole fx 1681.60"));
}

TEST_F(CalibCli, CommittedSampleHasTheVideoSizes) {
  const auto j = nlohmann::json::parse(run("calib info " + q(kYaml) + " --json").out);
  ASSERT_EQ(j["views"].size(), 4u);
  const int widths[] = {1080, 1080, 1088, 1088};
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(j["views"][i]["width"], widths[i]);
    EXPECT_EQ(j["views"][i]["height"], 1920);
  }
}

TEST_F(CalibCli, CommittedSampleIsWhatImportMakes) {
  const fs::path videos = fs::path(HYPOTRACK_SHARED_DATA) / "video/pose2sim_single";
  if (!fs::exists(videos / "cam01.mp4")) GTEST_SKIP() << "no shared videos at " << videos;
  const fs::path out = dir_ / "again.yaml";
  const cli_test::CliResult r = run("calib import " + q(kQca) + " " + q(out) + " --videos " + q(videos));
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("cam01.mp4 is 1080x1920"));
  EXPECT_EQ(slurp(out), slurp(kYaml));
}

TEST_F(CalibCli, BadInputFailsWithOneLineAndNoFile) {
  const fs::path out = dir_ / "out.yaml";
  EXPECT_THAT(expect_failure("calib import " + q(dir_ / "absent.qca.txt") + " " + q(out), out), HasSubstr("no such file"));
  const std::string qca = slurp(kQca);
  const fs::path truncated = write("truncated.qca.txt", qca.substr(0, qca.find('\n', qca.size() / 2) + 1));
  EXPECT_THAT(expect_failure("calib import " + q(truncated) + " " + q(out) + " --json", out), HasSubstr("> is never closed"));
  EXPECT_THAT(expect_failure("calib import " + q(kYaml) + " " + q(out), out), HasSubstr("not a Qualisys calibration"));
  EXPECT_THAT(expect_failure("calib import " + q(kQca) + " " + q(out) + " --videos " + q(dir_), out),
              HasSubstr("no video for camera 'cam01'"));
  EXPECT_THAT(expect_failure("calib info " + q(kQca), out), HasSubstr("%YAML:1.0"));
  const fs::path no_header = write("plain.yaml", slurp(kYaml).substr(10));
  EXPECT_THAT(expect_failure("calib info " + q(no_header), out), HasSubstr(no_header.string() + ":1: not an OpenCV YAML"));
  EXPECT_EQ(run("calib").rc, 2);  // a subcommand is required
}

}  // namespace
}  // namespace hypotrack
