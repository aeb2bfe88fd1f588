// The limits on sizes, counts, threads and memory: one line each, with the limit in it.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <thread>

#include "hypotrack/util/error.hpp"
#include "hypotrack/util/limits.hpp"

namespace hypotrack {
namespace {

using ::testing::HasSubstr;

std::string error_of(auto&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(Limits, CountAboveItsLimitNamesBoth) {
  EXPECT_NO_THROW(check_limit("--x", kMaxFrames, kMaxFrames));
  EXPECT_EQ(error_of([] { check_limit("synth: --empty-frames", 2000000000, kMaxFrames); }),
            "synth: --empty-frames 2000000000: more than the limit of 1000000 (docs/limits.md)");
}

TEST(Limits, ThreadsFollowTheCores) {
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  EXPECT_EQ(max_threads(), kMaxThreadsPerCore * cores);
  EXPECT_NO_THROW(check_threads("--threads", max_threads()));
  EXPECT_NO_THROW(check_threads("--threads", 0));
  EXPECT_THAT(error_of([] { check_threads("--threads", 100000); }),
              HasSubstr("--threads 100000: more than the limit of " + std::to_string(max_threads())));
}

TEST(Limits, MemoryBeyondTheMachineIsRefusedWithTheEstimate) {
  EXPECT_NO_THROW(check_memory("a run", 1 << 20));
  const double total = static_cast<double>(physical_memory_bytes());
  EXPECT_GT(total, 0);
  const std::string e = error_of([&] { check_memory("track: a batch", 4 * total); });
  EXPECT_THAT(e, HasSubstr("track: a batch needs about "));
  EXPECT_THAT(e, HasSubstr(" MiB of memory of this machine"));
}

}  // namespace
}  // namespace hypotrack
