// Input text files are checked before they are read: the wrong kind of file (a folder, a
// device, a FIFO, a symlink loop), a file larger than its kind's cap, or binary content is one
// clear Error at once; and no message carries raw bytes from a file.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "hypotrack/util/error.hpp"
#include "hypotrack/util/text_file.hpp"

namespace hypotrack {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr TextFileKind kSmall{"test", 1000};

class TextFile : public ::testing::Test {
protected:
  TextFile() : dir_(fs::temp_directory_path() / ("hypotrack_text_file_" + std::to_string(::getpid()))) {
    fs::create_directories(dir_);
  }
  ~TextFile() override { fs::remove_all(dir_); }

  fs::path write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name, std::ios::binary) << text;
    return dir_ / name;
  }
  static std::string error_of(const fs::path& path, const TextFileKind& kind = kSmall) {
    try {
      read_text_file(path, kind);
    } catch (const Error& e) {
      return e.what();
    }
    return "no error";
  }

  fs::path dir_;
};

TEST_F(TextFile, ReadsATextFileWhole) {
  const std::string text(70000, 'a');   // more than one block
  EXPECT_EQ(read_text_file(write("a.txt", text), {"test", 100000}), text);
  EXPECT_EQ(read_text_file(write("empty.txt", ""), kSmall), "");
}

TEST_F(TextFile, RefusesWhatIsNotARegularFile) {
  EXPECT_EQ(error_of(dir_ / "none.txt"), (dir_ / "none.txt").string() + ": no such file");
  EXPECT_EQ(error_of(dir_), dir_.string() + ": is a folder, not a test file");
  EXPECT_EQ(error_of("/dev/null"), "/dev/null: is a device, not a test file");
  EXPECT_EQ(error_of("/dev/zero"), "/dev/zero: is a device, not a test file");
  ASSERT_EQ(::mkfifo((dir_ / "fifo").c_str(), 0600), 0);
  EXPECT_EQ(error_of(dir_ / "fifo"), (dir_ / "fifo").string() + ": is a FIFO, not a test file");
  fs::create_symlink(dir_ / "loop", dir_ / "loop");
  EXPECT_EQ(error_of(dir_ / "loop"), (dir_ / "loop").string() + ": cannot be read (Too many levels of symbolic links)");
}

TEST_F(TextFile, RefusesAFileOverItsKindsCapBeforeReadingIt) {
  const fs::path sparse = dir_ / "sparse.txt";
  std::ofstream(sparse).close();
  fs::resize_file(sparse, 200u << 20);   // 200 MiB of holes, instant to make
  EXPECT_EQ(error_of(sparse), sparse.string() + ": is 200 MiB, more than the 1000 bytes a test file may be");
  // The real kinds leave room for the largest real files.
  EXPECT_GE(text_kind::kBvh.max_bytes, 100u << 20);
}

TEST_F(TextFile, RefusesBinaryContentAtTheFirstNul) {
  EXPECT_EQ(error_of(write("bin", std::string("HIERARCHY\0\x01\x02", 12))),
            (dir_ / "bin").string() + ": binary content (a NUL byte at offset 9), not a test file");
  // A NUL past the first block, and a file that is all zeros (a sparse file under the cap).
  const fs::path late = write("late", std::string(70000, 'a') + '\0');
  EXPECT_THAT(error_of(late, {"test", 1u << 20}), HasSubstr("a NUL byte at offset 70000"));
  const fs::path zeros = dir_ / "zeros";
  std::ofstream(zeros).close();
  fs::resize_file(zeros, 100u << 20);
  EXPECT_THAT(error_of(zeros, {"test", 200u << 20}), HasSubstr("a NUL byte at offset 0"));
}

TEST_F(TextFile, CapsAFileThatReportsNoSize) {
  // /proc files are regular files of size 0 whatever they hold.
  EXPECT_THAT(error_of("/proc/self/maps", {"test", 16}), HasSubstr("/proc/self/maps: is more than the 16 bytes a test file may be"));
}

TEST_F(TextFile, OpensForLinesAfterTheSameChecks) {
  std::ifstream in = open_text_file(write("l.jsonl", "one\ntwo\n"), kSmall);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, "one");
  EXPECT_THROW(open_text_file(write("b.jsonl", std::string("x\0", 2)), kSmall), Error);
  EXPECT_THROW(open_text_file("/dev/zero", kSmall), Error);
}

TEST(Printable, EscapesControlBytesAndBrokenUtf8) {
  EXPECT_EQ(printable("plain: 'ok' ü €"), "plain: 'ok' ü €");
  EXPECT_EQ(printable(std::string("a\0b", 3)), "a\\x00b");
  EXPECT_EQ(printable("line\nbreak\t\x1b[31m"), "line\\x0abreak\\x09\\x1b[31m");
  EXPECT_EQ(printable("\xff\xc3"), "\\xff\\xc3");   // not UTF-8, and a sequence cut short
  EXPECT_EQ(printable("\xc0\xaf"), "\\xc0\\xaf");   // an overlong '/'
  EXPECT_EQ(printable(printable("a\x01")), "a\\x01");   // idempotent: a message wrapped twice stays the same
}

TEST(Printable, LeavesOutTheMiddleOfAHugeMessage) {
  const std::string message = "file.bvh:1: expected 'HIERARCHY', found '" + std::string(1 << 20, 'x') + "'";
  const std::string out = printable(message);
  EXPECT_LE(out.size(), kMaxMessageBytes + 32);
  EXPECT_TRUE(out.starts_with("file.bvh:1: expected 'HIERARCHY', found 'xxx"));
  EXPECT_TRUE(out.ends_with("xxx'"));
  EXPECT_THAT(out, HasSubstr(" bytes ...] "));
}

TEST(Printable, EveryErrorIsPrintable) {
  EXPECT_STREQ(Error(std::string("bad \0 token", 11)).what(), "bad \\x00 token");
  try {
    fail_at("f\x1b.yaml", 2, "x");
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "f\\x1b.yaml:2: x");
  }
}

}  // namespace
}  // namespace hypotrack
