// Output files appear whole or not at all, also when the disk fills up or the writer fails
// half-way: a clear Error, no temporary file left, an existing target untouched.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sys/mount.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <sstream>
#include <string>

#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class AtomicFile : public ::testing::Test {
protected:
  AtomicFile() : dir_(fs::temp_directory_path() / ("hypotrack_atomic_" + std::to_string(::getpid()))) {
    fs::create_directories(dir_);
  }
  ~AtomicFile() override {
    if (mounted_) ::umount(dir_.c_str());
    fs::remove_all(dir_);
  }
  // A tmpfs of `size` over dir_ (root only); false where this process may not mount.
  bool mount_tmpfs(const char* options, unsigned long flags = 0) {
    mounted_ = ::mount("tmpfs", dir_.c_str(), "tmpfs", flags, options) == 0;
    return mounted_;
  }
  std::size_t entries() const {
    return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()));
  }

  fs::path dir_;
  bool mounted_ = false;
};

TEST_F(AtomicFile, WritesWholeFile) {
  write_file_atomic(dir_ / "a.txt", [](std::ostream& out) { out << "complete\n"; });
  EXPECT_EQ(slurp(dir_ / "a.txt"), "complete\n");
  EXPECT_EQ(entries(), 1u);
}

TEST_F(AtomicFile, WriterThatThrowsLeavesNothing) {
  write_file_atomic(dir_ / "a.txt", [](std::ostream& out) { out << "old\n"; });
  EXPECT_THROW(write_file_atomic(dir_ / "a.txt",
                                 [](std::ostream& out) {
                                   out << std::string(100000, 'x');
                                   throw Error("injected failure half-way");
                                 }),
               Error);
  EXPECT_EQ(slurp(dir_ / "a.txt"), "old\n");
  EXPECT_EQ(entries(), 1u);
}

TEST_F(AtomicFile, FailedStreamIsAnError) {
  try {
    write_file_atomic(dir_ / "a.txt", [](std::ostream& out) {
      out << "partial";
      out.setstate(std::ios::badbit);  // as a failing device would leave it
    });
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("a.txt: write failed"));
  }
  EXPECT_EQ(entries(), 0u);
}

TEST_F(AtomicFile, MissingFolderNamesTheReason) {
  try {
    write_file_atomic(dir_ / "none" / "a.txt", [](std::ostream& out) { out << "x"; });
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), (dir_ / "none" / "a.txt").string() + ": cannot open for writing: No such file or directory");
  }
}

TEST_F(AtomicFile, DiskFullLeavesNoPartialFileAndKeepsTheOldOne) {
  if (!mount_tmpfs("size=64k")) GTEST_SKIP() << "cannot mount a tmpfs here: " << std::strerror(errno);
  write_file_atomic(dir_ / "a.txt", [](std::ostream& out) { out << "old\n"; });
  try {
    write_file_atomic(dir_ / "a.txt", [](std::ostream& out) { out << std::string(1 << 20, 'x'); });
    FAIL() << "a 1 MiB file fitted a 64 KiB disk";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), (dir_ / "a.txt").string() + ": write failed: No space left on device");
  }
  EXPECT_EQ(slurp(dir_ / "a.txt"), "old\n");
  EXPECT_EQ(entries(), 1u);
}

TEST_F(AtomicFile, DiskFullImageLeavesNothing) {
  if (!mount_tmpfs("size=64k")) GTEST_SKIP() << "cannot mount a tmpfs here: " << std::strerror(errno);
  cv::Mat noise(512, 512, CV_8UC3);
  cv::RNG(7).fill(noise, cv::RNG::UNIFORM, 0, 256);  // incompressible: about 768 KiB of PNG
  try {
    write_image_atomic(dir_ / "noise.png", noise);
    FAIL() << "the image fitted a 64 KiB disk";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), (dir_ / "noise.png").string() + ": cannot write image");
  }
  EXPECT_EQ(entries(), 0u);
}

// render --out's images: the second failing (an empty image OpenCV refuses) leaves the first
// as it was and no temporary file.
TEST_F(AtomicFile, ImagesAppearTogetherOrNotAtAll) {
  const cv::Mat old(4, 4, CV_8UC1, cv::Scalar(1)), next(4, 4, CV_8UC1, cv::Scalar(2));
  write_image_atomic(dir_ / "a.png", old);
  const std::string before = slurp(dir_ / "a.png");
  try {
    write_images_atomic({{dir_ / "a.png", next}, {dir_ / "b.png", cv::Mat()}});
    FAIL() << "an empty image was written";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), (dir_ / "b.png").string() + ": cannot write image");
  }
  EXPECT_EQ(slurp(dir_ / "a.png"), before);
  EXPECT_EQ(entries(), 1u);
  write_images_atomic({{dir_ / "a.png", next}, {dir_ / "b.png", old}});
  EXPECT_NE(slurp(dir_ / "a.png"), before);
  EXPECT_EQ(slurp(dir_ / "b.png"), before);
  EXPECT_EQ(entries(), 2u);
}

TEST_F(AtomicFile, ReadOnlyFolderNamesTheReason) {
  if (!mount_tmpfs("size=16k", MS_RDONLY)) GTEST_SKIP() << "cannot mount a tmpfs here: " << std::strerror(errno);
  try {
    write_file_atomic(dir_ / "a.txt", [](std::ostream& out) { out << "x"; });
    FAIL() << "wrote to a read-only file system";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), (dir_ / "a.txt").string() + ": cannot open for writing: Read-only file system");
  }
  EXPECT_THROW(write_image_atomic(dir_ / "a.png", cv::Mat(4, 4, CV_8UC1, cv::Scalar(9))), Error);
  EXPECT_EQ(entries(), 0u);
}

// A folder is no file target: one line naming it, never a reason from a call that did not fail.
TEST_F(AtomicFile, FolderTargetIsAnError) {
  fs::create_directories(dir_ / "d");
  try {
    write_file_atomic(dir_ / "d", [](std::ostream& out) { out << "x"; });
    FAIL() << "wrote over a folder";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), (dir_ / "d").string() + ": cannot write file: it is a folder");
  }
  EXPECT_THROW(write_image_atomic(dir_ / "d", cv::Mat(4, 4, CV_8UC1, cv::Scalar(9))), Error);
  EXPECT_EQ(entries(), 1u);
}

// Identity, not names: the same file by another spelling or a hard link is refused, another
// file of the same content is not, and an output not there yet is no input.
TEST_F(AtomicFile, OutputThatIsAnInputIsRefused) {
  write_file_atomic(dir_ / "in.txt", [](std::ostream& out) { out << "input\n"; });
  fs::create_hard_link(dir_ / "in.txt", dir_ / "link.txt");
  fs::create_symlink(dir_ / "in.txt", dir_ / "sym.txt");
  write_file_atomic(dir_ / "copy.txt", [](std::ostream& out) { out << "input\n"; });
  const fs::path inputs[] = {dir_ / "in.txt"};
  for (const fs::path& same : {dir_ / "in.txt", dir_ / "." / "in.txt", dir_ / "link.txt", dir_ / "sym.txt"}) {
    try {
      check_not_an_input(same, inputs);
      FAIL() << same << " was taken for another file";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()), same.string() + ": the output is the input " + inputs[0].string() + "; refusing to overwrite it");
    }
  }
  EXPECT_NO_THROW(check_not_an_input(dir_ / "copy.txt", inputs));
  EXPECT_NO_THROW(check_not_an_input(dir_ / "new.txt", inputs));
  EXPECT_EQ(slurp(dir_ / "in.txt"), "input\n");
}

// An output folder: written whole, replaced only when it is the same command's and --force.
TEST_F(AtomicFile, OutputFolderReplacesOnlyItsOwnOutput) {
  const fs::path out = dir_ / "out";
  {
    OutputFolder folder(out, "observe", false);
    write_file_atomic(folder.path() / "a.txt", [](std::ostream& s) { s << "first\n"; });
    EXPECT_FALSE(fs::exists(out));
    folder.commit();
  }
  EXPECT_EQ(slurp(out / "a.txt"), "first\n");
  EXPECT_EQ(entries(), 1u);   // no temporary folder left
  // An earlier output: refused without --force, and by another command even with it.
  EXPECT_THAT([&] { OutputFolder f(out, "observe", false); }, ::testing::ThrowsMessage<Error>(HasSubstr("--force replaces it")));
  EXPECT_THAT([&] { OutputFolder f(out, "synth", true); },
              ::testing::ThrowsMessage<Error>(HasSubstr("holds files hypotrack synth did not write")));
  {
    OutputFolder folder(out, "observe", true);
    write_file_atomic(folder.path() / "b.txt", [](std::ostream& s) { s << "second\n"; });
    folder.commit();
  }
  EXPECT_FALSE(fs::exists(out / "a.txt"));
  EXPECT_EQ(slurp(out / "b.txt"), "second\n");
  EXPECT_EQ(entries(), 1u);   // the earlier output is gone, not set aside
  // Not committed (a failed run): the target as it was, nothing beside it.
  {
    OutputFolder folder(out, "observe", true);
    write_file_atomic(folder.path() / "c.txt", [](std::ostream& s) { s << "third\n"; });
  }
  EXPECT_EQ(slurp(out / "b.txt"), "second\n");
  EXPECT_EQ(entries(), 1u);
}

TEST_F(AtomicFile, OutputFolderNeverReplacesUserFiles) {
  fs::create_directories(dir_ / "mine");
  write_file_atomic(dir_ / "mine" / "keep.txt", [](std::ostream& s) { s << "mine\n"; });
  write_file_atomic(dir_ / "file", [](std::ostream& s) { s << "a file\n"; });
  for (const bool force : {false, true}) {
    try {
      OutputFolder folder(dir_ / "mine", "observe", force);
      FAIL() << "a folder of other files was taken";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()), (dir_ / "mine").string() +
                                           ": the output folder exists already and holds files hypotrack observe did not "
                                           "write; refusing to replace it");
    }
    EXPECT_THROW(OutputFolder(dir_ / "file", "observe", force), Error);
  }
  // A user folder named like the old fixed temporary name is not touched either.
  fs::create_directories(dir_ / "out.tmp-observe");
  { OutputFolder folder(dir_ / "out", "observe", false); }
  EXPECT_EQ(slurp(dir_ / "mine" / "keep.txt"), "mine\n");
  EXPECT_EQ(slurp(dir_ / "file"), "a file\n");
  EXPECT_TRUE(fs::is_directory(dir_ / "out.tmp-observe"));
  EXPECT_EQ(entries(), 3u);
  // An empty folder is taken (and stays a folder when the run fails).
  fs::create_directories(dir_ / "empty");
  {
    OutputFolder folder(dir_ / "empty", "observe", false);
    folder.commit();
  }
  EXPECT_TRUE(fs::exists(dir_ / "empty" / ".hypotrack-output"));
}

TEST_F(AtomicFile, OutputFolderOnReadOnlyDiskNamesTheReason) {
  if (!mount_tmpfs("size=16k", MS_RDONLY)) GTEST_SKIP() << "cannot mount a tmpfs here: " << std::strerror(errno);
  try {
    OutputFolder folder(dir_ / "out", "observe", false);
    FAIL() << "made a folder on a read-only file system";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), (dir_ / "out").string() + ": cannot create the output folder: Read-only file system");
  }
}

}  // namespace
}  // namespace hypotrack
