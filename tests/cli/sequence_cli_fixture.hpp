#pragma once
// A CliTest whose suite shares one synthetic sequence (Views views, Frames tracked frames) in a
// temporary folder named by `Name` and the process, made once and removed at the end.
#include <unistd.h>

#include <filesystem>
#include <string>

#include "../track/synthetic_sequence.hpp"
#include "cli_fixture.hpp"

namespace hypotrack::cli_test {

template <int Views, int Frames>
class SequenceCliTest : public CliTest {
protected:
  static void make_sequence(const std::string& name) {
    root_ = new std::filesystem::path(std::filesystem::temp_directory_path() / (name + "_" + std::to_string(::getpid())));
    seq_ = new track_test::SyntheticSequence(track_test::make_synthetic_sequence(*root_, Views, Frames));
  }
  static void TearDownTestSuite() {
    std::filesystem::remove_all(*root_);
    delete seq_;
    delete root_;
  }
  static inline std::filesystem::path* root_ = nullptr;
  static inline track_test::SyntheticSequence* seq_ = nullptr;
};

}  // namespace hypotrack::cli_test
