#pragma once
// Runs the real `hypotrack` binary as a user would, in a scratch folder: stdout, stderr and the
// exit code of each run, for every CLI test.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <unistd.h>

namespace hypotrack::cli_test {

struct CliResult {
  int rc = -1;
  std::string out, err;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class CliTest : public ::testing::Test {
protected:
  CliTest()
      : dir_(std::filesystem::temp_directory_path() /
             ("hypotrack_cli_" + flat(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
              std::to_string(::getpid()))) {
    std::filesystem::create_directories(dir_);
  }
  ~CliTest() override { std::filesystem::remove_all(dir_); }

  // Parameterised tests are named "Run/row": one folder level, so that remove_all takes it all.
  static std::string flat(std::string name) {
    std::replace(name.begin(), name.end(), '/', '_');
    return name;
  }

  CliResult run(const std::string& args) const {
    const auto err = dir_ / "stderr.txt";
    const std::string command = std::string("'") + HYPOTRACK_CLI + "' " + args + " 2>'" + err.string() + "'";
    CliResult r;
    FILE* pipe = ::popen(command.c_str(), "r");
    if (!pipe) return r;
    std::array<char, 4096> buffer{};
    std::size_t n = 0;
    while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) r.out.append(buffer.data(), n);
    const int status = ::pclose(pipe);
    r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.err = slurp(err);
    return r;
  }

  nlohmann::json run_json(const std::string& args) const {
    const auto r = run(args);
    EXPECT_EQ(r.rc, 0) << args << "\n" << r.err;
    return nlohmann::json::parse(r.out);
  }

  // A failing run: non-zero exit, nothing on stdout, the reason as the one last line of stderr
  // (progress lines may come before it), no output file left. Returns that line.
  std::string expect_failure(const std::string& args, const std::filesystem::path& output = {}) const {
    const CliResult r = run(args);
    EXPECT_NE(r.rc, 0) << args;
    EXPECT_EQ(r.out, "") << args;
    const auto last = r.err.rfind('\n', r.err.size() >= 2 ? r.err.size() - 2 : 0);
    const std::string reason = last == std::string::npos ? r.err : r.err.substr(last + 1);
    EXPECT_EQ(reason.rfind("hypotrack: error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(reason.begin(), reason.end(), '\n'), 1) << r.err;
    if (!output.empty()) {
      EXPECT_FALSE(std::filesystem::exists(output)) << output;
    }
    return reason;
  }

  // `name` may hold folders ("mine/keep.txt"): they are made first.
  std::filesystem::path write(const std::string& name, const std::string& text) const {
    std::filesystem::create_directories((dir_ / name).parent_path());
    std::ofstream(dir_ / name, std::ios::binary) << text;
    return dir_ / name;
  }

  static std::string quoted(const std::filesystem::path& p) { return "'" + p.string() + "'"; }
  static std::string sample(const char* name) {
    return (std::filesystem::path(HYPOTRACK_DATA_DIR) / "mocap" / name).string();
  }

  std::filesystem::path dir_;
};

}  // namespace hypotrack::cli_test
