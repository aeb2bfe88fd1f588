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

// A JSON-lines file of one line longer than the line cap (text_kind::kMaxRecordLine) is refused
// once that much is read, not read whole (a 2 GB line would be); lines within it read as lines.
TEST_F(TextFile, RefusesALineOverTheLineCap) {
  const TextFileKind records{"records", 4 * text_kind::kMaxRecordLine};
  const fs::path path = write("long.jsonl", "{}\n\n{\"last\": 1}");
  std::ifstream in = open_text_file(path, records);
  std::string line;
  ASSERT_TRUE(read_record_line(in, line, path, 1, records));
  EXPECT_EQ(line, "{}");
  ASSERT_TRUE(read_record_line(in, line, path, 2, records));
  EXPECT_EQ(line, "");
  ASSERT_TRUE(read_record_line(in, line, path, 3, records));
  EXPECT_EQ(line, "{\"last\": 1}");   // no newline at the end
  EXPECT_FALSE(read_record_line(in, line, path, 4, records));

  {
    std::ofstream out(path, std::ios::binary);
    out << "{}\n";
    const std::string block(1 << 20, 'x');
    for (std::size_t written = 0; written <= text_kind::kMaxRecordLine; written += block.size()) out << block;
  }
  std::ifstream again = open_text_file(path, records);
  ASSERT_TRUE(read_record_line(again, line, path, 1, records));
  try {
    read_record_line(again, line, path, 2, records);
    ADD_FAILURE() << "a line over the cap was read";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), path.string() + ":2: a line of more than 64 MiB, not a records file");
  }
  EXPECT_LE(line.size(), text_kind::kMaxRecordLine);
}

// A checkpoint is read whole, NUL bytes and all, after the checks of every input; its first line
// (the JSON) is held to the line cap.
TEST_F(TextFile, ReadsABinaryFileWholeWithItsFirstLineCapped) {
  const std::string text = std::string("{\"a\": 1}\n") + std::string("\0\1\2\n\0", 5) + std::string(70000, 'b');
  EXPECT_EQ(read_binary_file(write("c.json", text), {"checkpoint", 100000}), text);
  EXPECT_THROW(read_binary_file("/dev/zero", kSmall), Error);
  const fs::path one_line = write("line.json", std::string(text_kind::kMaxRecordLine + (1 << 17), 'c'));
  try {
    read_binary_file(one_line, {"checkpoint", 4 * text_kind::kMaxRecordLine});
    ADD_FAILURE() << "a first line over the cap was read";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), one_line.string() + ":1: a line of more than 64 MiB, not a checkpoint file");
  }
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
