// The batch machinery with a deterministic runner defined here: SHA-256 against coreutils'
// sha256sum, XXH3-128 against xxhsum, manifests, shards, checksummed checkpoints (blobs copied or
// written from where they lie), writes in parts, resume, failures, fingerprints.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <functional>
#include <fstream>
#include <sstream>
#include <sys/mount.h>
#include <unistd.h>

#include "hypotrack/batch/batch.hpp"
#include "hypotrack/batch/checkpoint.hpp"
#include "hypotrack/batch/lock.hpp"
#include "hypotrack/batch/manifest.hpp"
#include "hypotrack/batch/report.hpp"
#include "hypotrack/batch/sha256.hpp"
#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/text_file.hpp"
#include "hypotrack/util/temp_folder.hpp"

namespace hypotrack::batch {
namespace {
namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void spit(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

std::string shell(const std::string& command) {
  std::string out;
  FILE* pipe = ::popen(command.c_str(), "r");
  char buffer[256];
  while (pipe && std::fgets(buffer, sizeof buffer, pipe)) out += buffer;
  if (pipe) ::pclose(pipe);
  return out;
}

class BatchTest : public ::testing::Test {
protected:
  BatchTest() : dir_(fs::temp_directory_path() / ("hypotrack_batch_" + std::to_string(::getpid()))) {
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "in");
    for (const char* f : {"a.avi", "b.avi", "c.avi", "calib.yaml", "pose.json"}) spit(dir_ / "in" / f, std::string("content of ") + f);
  }
  ~BatchTest() override { fs::remove_all(dir_); }

  Manifest manifest(const std::string& yaml) { return parse_manifest(yaml, dir_ / "in" / "m.yaml"); }
  std::string error_of(const std::string& yaml) {
    try {
      manifest(yaml);
    } catch (const Error& e) {
      return e.what();
    }
    return "no error";
  }
  fs::path dir_;
};

TEST(Sha256, KnownVectors) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  Sha256 h;   // a million 'a', fed in uneven pieces
  const std::string piece(997, 'a');
  std::size_t left = 1000000;
  while (left > 0) {
    const auto n = std::min(left, piece.size());
    h.update(piece.data(), n);
    left -= n;
  }
  EXPECT_EQ(h.hex(), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

// The CPU's SHA instructions (where there are any) and the portable code agree at every length
// around the block size and on megabytes fed in uneven pieces.
TEST(Sha256, HardwareAndPortableAgree) {
  if (!Sha256::hardware_available()) GTEST_SKIP() << "this CPU has no SHA instructions: only the portable code runs";
  std::string data(3 << 20, '\0');
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<char>((i * 2654435761u) >> 11);
  for (std::size_t n = 0; n <= 200; ++n) {
    Sha256 hw, sw(false);
    hw.update(data.data(), n);
    sw.update(data.data(), n);
    EXPECT_EQ(hw.hex(), sw.hex()) << n;
  }
  Sha256 hw, sw(false);
  for (std::size_t at = 0, piece = 1; at < data.size(); at += piece, piece = piece * 3 % 100003 + 1) {
    hw.update(data.data() + at, std::min(piece, data.size() - at));
    sw.update(data.data() + at, std::min(piece, data.size() - at));
  }
  EXPECT_EQ(hw.hex(), sw.hex());
  Sha256 portable(false);
  portable.update("abc");
  EXPECT_EQ(portable.hex(), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

// XXH3-128 (checkpoint and result checksums, the outputs' digest) against xxHash's own xxhsum -H2
// (Debian's xxhash) on megabytes fed in uneven pieces, and the published empty-input value.
TEST_F(BatchTest, Xxh128AgreesWithXxhsum) {
  EXPECT_EQ(Xxh128().hex(), "99aa06d3014798d86001c324468d497f");
  if (std::system("command -v xxhsum >/dev/null") != 0) GTEST_SKIP() << "xxhsum is not installed (Debian: xxhash)";
  std::string data(3 << 20, '\0');
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<char>((i * 2654435761u) >> 13);
  for (const std::size_t n : {std::size_t{3}, std::size_t{240}, std::size_t{1000}, data.size()}) {
    spit(dir_ / "x.bin", data.substr(0, n));
    Xxh128 h;
    for (std::size_t at = 0, piece = 1; at < n; at += piece, piece = piece * 3 % 100003 + 1) h.update(data.data() + at, std::min(piece, n - at));
    EXPECT_EQ(h.hex(), shell("xxhsum -H2 '" + (dir_ / "x.bin").string() + "'").substr(0, 32)) << n;
  }
}

TEST_F(BatchTest, FingerprintHashesTheFirstMiBLikeSha256sum) {
  std::string data(3 << 20, '\0');
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<char>((i * 2654435761u) >> 13);
  const auto file = dir_ / "big.bin";
  spit(file, data);
  const auto fp = fingerprint_file(file);
  EXPECT_EQ(fp["size"].get<std::size_t>(), data.size());
  const auto expected = shell("head -c 1048576 '" + file.string() + "' | sha256sum").substr(0, 64);
  EXPECT_EQ(fp["head_sha256"].get<std::string>(), expected);
  EXPECT_EQ(sha256_hex(data), shell("sha256sum '" + file.string() + "'").substr(0, 64));
}

TEST_F(BatchTest, ManifestResolvesPathsAndMergesOptions) {
  const auto m = manifest(R"(
defaults: {iterations: 4, seed: 7}
sequences:
  - name: walk_a
    videos: [a.avi, b.avi]
    calib: calib.yaml
    init: pose.json
    frames: "2:20:2"
    options: {seed: 9}
  - {name: walk_b, videos: [c.avi], calib: calib.yaml, init: pose.json}
)");
  ASSERT_EQ(m.sequences.size(), 2u);
  EXPECT_EQ(m.sequences[0].videos[1], (dir_ / "in" / "b.avi").lexically_normal());
  EXPECT_EQ(m.sequences[0].frames.to_string(), "2:20:2");
  EXPECT_EQ(m.sequences[0].options, (nlohmann::json{{"iterations", 4}, {"seed", 9}}));
  EXPECT_EQ(m.sequences[1].options, (nlohmann::json{{"iterations", 4}, {"seed", 7}}));
  EXPECT_EQ(m.sequences[1].frames.to_string(), FrameRange{}.to_string());
  EXPECT_FALSE(m.sequences[0].truth);
  // Ground truth: a synth folder means its markers.jsonl, and the truth is fingerprinted.
  fs::create_directories(dir_ / "in" / "synth");
  spit(dir_ / "in" / "synth" / "markers.jsonl", "{}\n");
  const auto t = manifest("sequences:\n  - {name: a, videos: [a.avi], calib: calib.yaml, init: pose.json, truth: synth/}\n");
  EXPECT_EQ(t.sequences[0].truth, dir_ / "in" / "synth" / "markers.jsonl");
  nlohmann::json inputs;
  (void)sequence_fingerprint(t.sequences[0], "r", &inputs);
  EXPECT_EQ(inputs.back()["path"], (dir_ / "in" / "synth" / "markers.jsonl").string());
  // The same manifest as JSON means the same.
  const auto j = parse_manifest(R"({"defaults": {"iterations": 4, "seed": 7}, "sequences": [
      {"name": "walk_b", "videos": ["c.avi"], "calib": "calib.yaml", "init": "pose.json"}]})",
                                dir_ / "in" / "m.json");
  EXPECT_EQ(j.sequences[0].options, m.sequences[1].options);
  EXPECT_EQ(j.sequences[0].videos, m.sequences[1].videos);
}

TEST_F(BatchTest, ManifestErrorsNameSequenceAndKey) {
  const std::string head = "sequences:\n  - {name: a, videos: [a.avi], calib: calib.yaml, init: pose.json}\n";
  const auto m = (dir_ / "in" / "m.yaml").string();
  EXPECT_EQ(error_of(head + "  - {name: walk_b, calib: calib.yaml, init: pose.json}\n"), m + ": sequences[1] (walk_b).videos: missing");
  EXPECT_EQ(error_of(head + "  - {name: walk_b, videos: [a.avi, nope.avi], calib: calib.yaml, init: pose.json}\n"),
            m + ": sequences[1] (walk_b).videos[1]: file not found: " + (dir_ / "in" / "nope.avi").string());
  EXPECT_EQ(error_of(head + "  - {name: A, videos: [a.avi], calib: calib.yaml, init: pose.json}\n"),
            m + ": sequences[1] (A).name: output folder 'A' is also sequences[0]'s");
  EXPECT_EQ(error_of(head + "  - {name: b, videos: [a.avi], calib: calib.yaml, init: walk.bvh}\n"),
            m + ": sequences[1] (b).init: 'walk.bvh': expected FILE.bvh:FRAME or a pose .json");
  EXPECT_EQ(error_of(head + "  - {name: b, videos: [a.avi], calib: calib.yaml, init: pose.json, frame: 3}\n"),
            m + ": sequences[1] (b).frame: unknown key (expected name, videos, calib, init, skeleton, frames, truth, options)");
  EXPECT_EQ(error_of(head + "  - {name: b, videos: [a.avi], calib: calib.yaml, init: pose.json, truth: .}\n"),
            m + ": sequences[1] (b).truth: folder without markers.jsonl: " + (dir_ / "in").string());
  EXPECT_EQ(error_of(head + "  - {name: b, videos: [a.avi], calib: calib.yaml, init: pose.json, truth: a.avi}\n"),
            m + ": sequences[1] (b).truth: 'a.avi': expected a synth folder, a markers .jsonl or a .bvh");
  EXPECT_EQ(error_of(head + "  - {name: b, videos: [a.avi], calib: calib.yaml, init: pose.json, truth: t.bvh}\n"),
            m + ": sequences[1] (b).truth: file not found: " + (dir_ / "in" / "t.bvh").string());
  EXPECT_EQ(error_of(head + "  - {name: b, videos: [a.avi], calib: calib.yaml, init: pose.json, frames: \"9:3\"}\n"),
            m + ": sequences[1] (b).frames: --frames '9:3': the stop must be >= the start");
  EXPECT_EQ(error_of(head + "  - {name: ../b, videos: [a.avi], calib: calib.yaml, init: pose.json}\n"),
            m + ": sequences[1] (../b).name: '../b' is not a folder name (letters, digits, '_', '-', '.', not starting with '.')");
  EXPECT_EQ(error_of("sequences: []\n"), m + ": sequences: expected a non-empty list of sequences");
  EXPECT_EQ(error_of(head + "extra: 1\n"), m + ": extra: unknown key (expected defaults, sequences)");
}

TEST(Shard, SplitIsDeterministicAndCoversEverySequenceOnce) {
  std::vector<int> seen(11, 0);
  for (int i = 0; i < 4; ++i)
    for (auto k : shard_sequences(11, {i, 4})) ++seen[k];
  EXPECT_EQ(seen, std::vector<int>(11, 1));
  EXPECT_EQ(shard_sequences(11, {1, 4}), (std::vector<std::size_t>{1, 5, 9}));
  EXPECT_EQ(parse_shard("2/5").index, 2);
  for (const char* bad : {"5/5", "1", "a/3", "-1/3", "1/0", "1/3x"}) EXPECT_THROW(parse_shard(bad), Error) << bad;
  ::setenv("SLURM_ARRAY_TASK_ID", "12", 1);
  ::setenv("SLURM_ARRAY_TASK_MIN", "10", 1);
  ::setenv("SLURM_ARRAY_TASK_COUNT", "4", 1);
  const auto env = shard_from_environment();
  ASSERT_TRUE(env);
  EXPECT_EQ(env->index, 2);
  EXPECT_EQ(env->count, 4);
  ::unsetenv("SLURM_ARRAY_TASK_ID");
  EXPECT_FALSE(shard_from_environment());
}

TEST_F(BatchTest, CorruptedCheckpointFallsBackToThePreviousOne) {
  CheckpointStore store(dir_ / "ck");
  // Binary values (a background model's bytes) are stored as raw blobs after the JSON line.
  const auto blob = [](int i) {
    std::vector<std::uint8_t> bytes(1000 + i);
    for (std::size_t k = 0; k < bytes.size(); ++k) bytes[k] = static_cast<std::uint8_t>(k * 7 + i);
    return nlohmann::json::binary(bytes);
  };
  for (int i = 1; i <= 4; ++i) store.write({{"n", i}, {"state", {{"a", blob(i)}, {"b", {blob(-i), "text"}}}}});
  EXPECT_FALSE(fs::exists(dir_ / "ck" / "checkpoint-000002.json"));   // the last two are kept
  std::vector<std::string> notes;
  const auto any = [](const nlohmann::json&, std::string&) { return true; };
  const auto newest = store.newest_usable(any, notes);
  ASSERT_TRUE(newest);
  EXPECT_EQ(newest->envelope, (nlohmann::json{{"n", 4}, {"state", {{"a", blob(4)}, {"b", {blob(-4), "text"}}}}}));
  auto text = slurp(dir_ / "ck" / "checkpoint-000004.json");
  EXPECT_EQ(text.find('\n'), nlohmann::json({{"n", 4}, {"state", {{"a", {{"$blob", {0, 1004}}}}, {"b", {{{"$blob", {1004, 996}}}, "text"}}}}})
                                  .dump()
                                  .size());   // the JSON line, then 2000 bytes of blobs
  text[text.find('\n') + 1500] ^= 1;   // inside the second blob
  spit(dir_ / "ck" / "checkpoint-000004.json", text);
  const auto loaded = store.newest_usable(any, notes);
  ASSERT_TRUE(loaded);
  EXPECT_EQ(loaded->envelope["n"], 3);
  EXPECT_EQ(loaded->envelope["state"]["b"][0], blob(-3));
  EXPECT_EQ(notes, std::vector<std::string>{"checkpoint-000004.json: checksum mismatch"});
  spit(dir_ / "ck" / "checkpoint-000003.json", slurp(dir_ / "ck" / "checkpoint-000003.json").substr(0, 10));
  notes.clear();
  EXPECT_FALSE(store.newest_usable(any, notes));
  EXPECT_EQ(notes.size(), 2u);
}

// A blob written from where it lies ({"$ref": i}: the parts of a background model) makes the
// same file, byte for byte, as the same bytes copied into a JSON binary value; read back it is one.
TEST_F(BatchTest, ReferencedBlobsAreWrittenAsCopiedOnesAre) {
  std::vector<std::uint8_t> model(5000), header{1, 2, 3};
  for (std::size_t k = 0; k < model.size(); ++k) model[k] = static_cast<std::uint8_t>(k * 13);
  std::vector<std::uint8_t> whole = header;
  whole.insert(whole.end(), model.begin(), model.end());
  const auto appearance = nlohmann::json::binary({9, 8, 7});
  CheckpointStore copied(dir_ / "copied"), referenced(dir_ / "referenced");
  copied.write({{"n", 1}, {"state", {{"appearance", appearance}, {"backgrounds", {nlohmann::json::binary(whole)}}}}});
  const std::vector<BlobParts> blobs{{std::span(header), std::span(model).first(2000), std::span(model).subspan(2000)}};
  referenced.write({{"n", 1}, {"state", {{"appearance", appearance}, {"backgrounds", {{{"$ref", 0}}}}}}}, blobs);
  const auto a = slurp(dir_ / "copied" / "checkpoint-000001.json"), b = slurp(dir_ / "referenced" / "checkpoint-000001.json");
  EXPECT_EQ(a.size(), 5003 + 3 + a.find('\n') + 1 + 44);   // line, newline, blobs, "\n#xxh3-128 " + 32 digits + "\n"
  EXPECT_EQ(a, b);
  std::vector<std::string> notes;
  const auto loaded = referenced.newest_usable([](const nlohmann::json&, std::string&) { return true; }, notes);
  ASSERT_TRUE(loaded);
  EXPECT_EQ(loaded->envelope["state"]["backgrounds"][0], nlohmann::json::binary(whole));
  EXPECT_THROW(referenced.write({{"state", {{"$ref", 1}}}}, blobs), Error);   // no such blob
}

// Files checksummed before XXH3 (a "#sha256" trailer line) still read, and still catch damage.
TEST_F(BatchTest, OlderSha256ChecksumsStillRead) {
  const std::string body = "{\"fingerprint\":\"f\"}";
  spit(dir_ / "old.json", body + "\n#sha256 " + sha256_hex(body + "\n") + "\n");
  std::string why;
  EXPECT_EQ(read_checksummed(dir_ / "old.json", why).value_or("unread: " + why), body);
  spit(dir_ / "old.json", "{\"fingerprint\":\"g\"}\n#sha256 " + sha256_hex(body + "\n") + "\n");
  EXPECT_FALSE(read_checksummed(dir_ / "old.json", why));
  EXPECT_EQ(why, "checksum mismatch");
  write_checksummed(dir_ / "new.json", body);
  EXPECT_EQ(read_checksummed(dir_ / "new.json", why).value_or("unread: " + why), body);
  spit(dir_ / "new.json", slurp(dir_ / "new.json").substr(0, body.size() + 20));
  EXPECT_FALSE(read_checksummed(dir_ / "new.json", why));
  EXPECT_EQ(why, "no checksum line (cut short)");
}

// A checkpoint or result that is not a file, or whose JSON line runs past the line cap, is
// passed over with the reason (the sequence resumes from an older one or starts again), never
// waited on or read whole.
TEST_F(BatchTest, CheckpointsThatAreNotFilesArePassedOver) {
  std::string why;
  EXPECT_FALSE(read_checksummed(dir_ / "none.json", why));
  EXPECT_EQ(why, "missing");
  ASSERT_EQ(::mkfifo((dir_ / "fifo.json").c_str(), 0600), 0);
  EXPECT_FALSE(read_checksummed(dir_ / "fifo.json", why));
  EXPECT_EQ(why, (dir_ / "fifo.json").string() + ": is a FIFO, not a checkpoint file");
  fs::create_symlink("/dev/zero", dir_ / "zero.json");
  EXPECT_FALSE(read_checksummed(dir_ / "zero.json", why));
  EXPECT_EQ(why, (dir_ / "zero.json").string() + ": is a device, not a checkpoint file");
  fs::create_symlink("nowhere", dir_ / "dangling.json");
  EXPECT_FALSE(read_checksummed(dir_ / "dangling.json", why));
  EXPECT_EQ(why, (dir_ / "dangling.json").string() + ": no such file");
  spit(dir_ / "long.json", std::string(text_kind::kMaxRecordLine + (1 << 17), '1') + "\n#xxh3-128 " + std::string(32, '0') + "\n");
  EXPECT_FALSE(read_checksummed(dir_ / "long.json", why));
  EXPECT_EQ(why, (dir_ / "long.json").string() + ":1: a line of more than 64 MiB, not a checkpoint file");
}

// write_parts_atomic: the parts one after another, the hook when half the bytes are in the
// temporary file; a full disk (a real tmpfs) names the reason, keeps the old file, leaves no temporary one.
TEST_F(BatchTest, PartsAreWrittenWholeOrNotAtAll) {
  const std::string a(1000, 'a'), b = "bb", c(3001, 'c');
  const std::vector<std::string_view> parts{a, "", b, c};
  const auto target = dir_ / "parts.bin";
  std::uintmax_t at_halfway = 0;
  write_parts_atomic(target, parts, [&] {
    for (const auto& e : fs::directory_iterator(dir_))
      if (e.path().filename().string().starts_with(".parts.tmp")) at_halfway = e.file_size();
  });
  EXPECT_EQ(slurp(target), a + b + c);
  EXPECT_EQ(at_halfway, (a.size() + b.size() + c.size()) / 2);
  if (::geteuid() != 0) GTEST_SKIP() << "mounting a small tmpfs needs root";
  const auto disk = dir_ / "disk";
  fs::create_directories(disk);
  if (::mount("tmpfs", disk.c_str(), "tmpfs", 0, "size=64k") != 0) GTEST_SKIP() << "cannot mount a tmpfs here";
  write_parts_atomic(disk / "f.bin", parts);
  const std::string big(1 << 20, 'x');
  std::string what;
  try {
    write_parts_atomic(disk / "f.bin", std::vector<std::string_view>{big});
  } catch (const Error& e) {
    what = e.what();
  }
  const auto kept = slurp(disk / "f.bin");
  const auto entries = std::distance(fs::directory_iterator(disk), fs::directory_iterator());
  ::umount(disk.c_str());
  EXPECT_EQ(what, (disk / "f.bin").string() + ": write failed: No space left on device");
  EXPECT_EQ(kept, a + b + c);
  EXPECT_EQ(entries, 1);
}

TEST_F(BatchTest, RestoreCutsOutputsBackToTheSnapshot) {
  const auto out = dir_ / "out";
  fs::create_directories(out / "sub");
  spit(out / "log.jsonl", "one\n");
  spit(out / "sub" / "x.png", "x");
  const auto snap = snapshot_files(out);
  spit(out / "log.jsonl", "one\ntwo\n");
  spit(out / "late.json", "{}");
  std::string why;
  ASSERT_TRUE(restore_files(out, snap, why)) << why;
  EXPECT_EQ(slurp(out / "log.jsonl"), "one\n");
  EXPECT_FALSE(fs::exists(out / "late.json"));
  fs::remove(out / "sub" / "x.png");
  EXPECT_FALSE(restore_files(out, snap, why));
  EXPECT_EQ(why, "output sub/x.png is missing");
}

// A deterministic stand-in for the tracker: appends one line per frame with a running sum
// (its state), and throws at frame `interrupt_at` once to stand for a crash.
struct CountingRunner {
  int interrupt_at = -1;
  int* calls = nullptr;
  SequenceOutcome operator()(const SequenceSpec& spec, const std::optional<Checkpoint>& resume, CheckpointSink& sink) const {
    if (calls) ++*calls;
    if (spec.name == "broken") throw Error(spec.videos[0].string() + ": cannot decode");
    long sum = resume ? resume->state["sum"].get<long>() : 0;
    const int end = spec.frames.stop < 0 ? 30 : spec.frames.stop;
    std::ofstream out(spec.out_dir / "track.jsonl", std::ios::app);
    int frame = resume ? resume->next_frame : spec.frames.start;
    for (; frame < end; frame += spec.frames.step) {
      if (frame == interrupt_at && !resume) throw Error("interrupted");
      sum += frame * frame;
      out << "{\"frame\":" << frame << ",\"sum\":" << sum << "}\n";
      sink.frame_done(frame, end, frame, 0);
      if (sink.due()) {
        out.flush();
        sink.save(frame + spec.frames.step, [&] { return CheckpointState{{{"sum", sum}}, {}}; });
      }
    }
    return {end - spec.frames.start, {}, nullptr};
  }
};

TEST_F(BatchTest, ResumesSkipsRestartsAndRecordsFailures) {
  const auto m = manifest(R"(
sequences:
  - {name: one, videos: [a.avi], calib: calib.yaml, init: pose.json}
  - {name: broken, videos: [b.avi], calib: calib.yaml, init: pose.json}
  - {name: two, videos: [c.avi], calib: calib.yaml, init: pose.json, frames: "3:25"}
)");
  BatchOptions reference;
  reference.out = dir_ / "ref";
  reference.checkpoint_every = 4;
  reference.checkpoint_seconds = 0;
  reference.progress = false;
  const auto ref = run_batch(m, reference, CountingRunner{});
  EXPECT_EQ(ref["sequences"][1]["status"], "failed");
  EXPECT_EQ(ref["sequences"][1]["reason"], (dir_ / "in" / "b.avi").string() + ": cannot decode");
  EXPECT_EQ(ref["sequences"][2]["frames"], 22);
  EXPECT_TRUE(fs::exists(dir_ / "ref" / "summary.json"));
  EXPECT_TRUE(fs::exists(dir_ / "ref" / "report.html"));

  BatchOptions options = reference;
  options.out = dir_ / "run";
  const auto first = run_batch(m, options, CountingRunner{17});
  EXPECT_EQ(first["sequences"][0]["reason"], "interrupted");
  EXPECT_FALSE(fs::exists(dir_ / "run" / "one"));   // unfinished outputs never appear
  int calls = 0;
  const auto second = run_batch(m, options, CountingRunner{-1, &calls});
  EXPECT_EQ(second["sequences"][0]["resumed_from"], 16);
  EXPECT_EQ(second["sequences"][2]["skipped"], false);   // `two` failed at 17 as well, then resumed
  for (const char* name : {"one", "two"}) EXPECT_EQ(slurp(dir_ / "run" / name / "track.jsonl"), slurp(dir_ / "ref" / name / "track.jsonl"));
  EXPECT_EQ(second["sequences"][0]["outputs_digest"], ref["sequences"][0]["outputs_digest"]);

  calls = 0;
  const auto third = run_batch(m, options, CountingRunner{-1, &calls});
  EXPECT_EQ(calls, 1);   // only the broken one runs again
  EXPECT_EQ(third["sequences"][0]["skipped"], true);

  spit(dir_ / "in" / "c.avi", "changed content");   // a changed input restarts that sequence only
  calls = 0;
  const auto fourth = run_batch(m, options, CountingRunner{-1, &calls});
  EXPECT_EQ(calls, 2);
  EXPECT_EQ(fourth["sequences"][2]["skipped"], false);
  EXPECT_TRUE(fourth["sequences"][2]["resumed_from"].is_null());
  EXPECT_NE(fourth["sequences"][2]["fingerprint"], third["sequences"][2]["fingerprint"]);
}

// A finished sequence is skipped only while its outputs are as they were finished (per-file
// XXH3-128 digests in result.json): a deleted or altered output, or a missing folder, makes the
// next run track it again, to the same outputs, saying why on stderr and in its notes.
TEST_F(BatchTest, AlteredOrMissingOutputsAreTrackedAgain) {
  const auto m = manifest(R"(
sequences:
  - {name: one, videos: [a.avi], calib: calib.yaml, init: pose.json, frames: "0:8"}
)");
  BatchOptions options;
  options.out = dir_ / "run";
  options.progress = false;
  const auto ref = run_batch(m, options, CountingRunner{});
  const auto output = dir_ / "run" / "one" / "track.jsonl";
  const std::string done = slurp(output);
  int calls = 0;
  EXPECT_EQ(run_batch(m, options, CountingRunner{-1, &calls})["sequences"][0]["skipped"], true);
  EXPECT_EQ(calls, 0);
  const std::vector<std::pair<std::string, std::function<void()>>> damage = {
      {"track.jsonl is missing", [&] { fs::remove(output); }},
      {"track.jsonl was changed", [&] { spit(output, done.substr(0, done.size() / 2)); }},
      {"extra.txt was added", [&] { spit(output.parent_path() / "extra.txt", "x"); }},
      {"its finished outputs are missing", [&] { fs::remove_all(output.parent_path()); }}};
  for (const auto& [why, make] : damage) {
    make();
    calls = 0;
    testing::internal::CaptureStderr();
    const auto again = run_batch(m, options, CountingRunner{-1, &calls});
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_EQ(calls, 1) << why;
    EXPECT_EQ(err, "batch: one: " + why + "; tracking it again\n");
    EXPECT_EQ(again["sequences"][0]["skipped"], false);
    EXPECT_EQ(again["sequences"][0]["notes"], nlohmann::json::array({why + "; tracked again"}));
    EXPECT_EQ(again["sequences"][0]["outputs_digest"], ref["sequences"][0]["outputs_digest"]);
    EXPECT_FALSE(again["sequences"][0].contains("output_files"));   // in result.json only
    EXPECT_EQ(slurp(output), done);
  }
}

// A lock is one holder's at a time, released with it (or with its process, however it ends);
// the file says who holds it.
TEST_F(BatchTest, LocksAreExclusiveAndNameTheirHolder) {
  const auto file = dir_ / "lock";
  {
    const LockFile held(file, "a note");
    try {
      const LockFile second(file, "other");
      ADD_FAILURE() << "a second holder";
    } catch (const LockBusy& e) {
      const std::string prefix = fmt::format("pid {} on host ", ::getpid());
      EXPECT_EQ(e.holder().rfind(prefix, 0), 0u) << e.holder();
      EXPECT_TRUE(e.holder().ends_with(" (a note)")) << e.holder();
      EXPECT_NE(e.holder().find(" since 20"), std::string::npos) << e.holder();
      EXPECT_EQ(std::string(e.what()), file.string() + ": held by " + e.holder());
    }
  }
  const LockFile again(file, "free again");
  // Something else in the lock's place is refused at once, not waited on (a FIFO would block a read).
  ASSERT_EQ(::mkfifo((dir_ / "fifo-lock").c_str(), 0600), 0);
  try {
    const LockFile fifo(dir_ / "fifo-lock", "note");
    ADD_FAILURE() << "a FIFO taken as a lock";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), (dir_ / "fifo-lock").string() + ": is not a regular file, so not a lock file");
  }
}

// A second run of the same shard on a folder in use refuses before touching anything; a
// sequence another run holds (a run with another shard count) fails in this one, naming it.
TEST_F(BatchTest, ConcurrentRunsOfOneFolderAreRefused) {
  const auto m = manifest(R"(
sequences:
  - {name: one, videos: [a.avi], calib: calib.yaml, init: pose.json, frames: "0:8"}
  - {name: two, videos: [b.avi], calib: calib.yaml, init: pose.json, frames: "0:8"}
)");
  BatchOptions options;
  options.out = dir_ / "run";
  options.progress = false;
  fs::create_directories(dir_ / "run" / ".batch" / "two");
  {
    const LockFile other(dir_ / "run" / ".batch" / "lock-0-of-1", "hypotrack batch, shard 0/1");
    try {
      run_batch(m, options, CountingRunner{});
      ADD_FAILURE() << "ran beside another run";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()).rfind((dir_ / "run").string() + ": another batch run is writing this folder: pid ", 0), 0u)
          << e.what();
    }
    EXPECT_FALSE(fs::exists(dir_ / "run" / "one"));
  }
  const LockFile sequence(dir_ / "run" / ".batch" / "two" / "lock", "hypotrack batch, shard 1/2");
  const auto summary = run_batch(m, options, CountingRunner{});
  EXPECT_EQ(summary["sequences"][0]["status"], "done");
  EXPECT_EQ(summary["sequences"][1]["status"], "failed");
  EXPECT_EQ(summary["sequences"][1]["reason"].get<std::string>().rfind((dir_ / "run" / ".batch" / "two" / "lock").string() + ": held by pid ", 0), 0u)
      << summary["sequences"][1]["reason"];
}

// A checkpoint needs K frames and S seconds since the last one: with S longer than the run
// there is none, and a killed run then starts over, to the same outputs.
TEST_F(BatchTest, CheckpointsWaitForFramesAndSeconds) {
  const auto m = manifest("sequences:\n  - {name: one, videos: [a.avi], calib: calib.yaml, init: pose.json}\n");
  BatchOptions options;
  options.progress = false;
  options.checkpoint_every = 4;
  options.out = dir_ / "frames";
  options.checkpoint_seconds = 0;
  EXPECT_EQ(run_batch(m, options, CountingRunner{})["sequences"][0]["timing"]["checkpoints"], 7);   // 30 frames
  options.out = dir_ / "seconds";
  options.checkpoint_seconds = 3600;
  EXPECT_EQ(run_batch(m, options, CountingRunner{})["sequences"][0]["timing"]["checkpoints"], 0);
  options.out = dir_ / "killed";
  EXPECT_EQ(run_batch(m, options, CountingRunner{17})["sequences"][0]["status"], "failed");
  const auto again = run_batch(m, options, CountingRunner{});
  EXPECT_TRUE(again["sequences"][0]["resumed_from"].is_null());
  EXPECT_EQ(slurp(dir_ / "killed" / "one" / "track.jsonl"), slurp(dir_ / "frames" / "one" / "track.jsonl"));
  options.checkpoint_seconds = -1;
  EXPECT_THROW(options.validate(), Error);
}

TEST_F(BatchTest, ShardSummariesMergeIntoTheWholeBatch) {
  const auto m = manifest(R"(
sequences:
  - {name: s0, videos: [a.avi], calib: calib.yaml, init: pose.json, frames: "0:9"}
  - {name: s1, videos: [b.avi], calib: calib.yaml, init: pose.json, frames: "0:7"}
  - {name: s2, videos: [c.avi], calib: calib.yaml, init: pose.json, frames: "0:5"}
)");
  BatchOptions options;
  options.out = dir_ / "whole";
  options.progress = false;
  options.jobs = 2;
  run_batch(m, options, CountingRunner{});
  std::vector<nlohmann::json> shards;
  options.jobs = 1;
  options.out = dir_ / "sharded";
  for (int i = 0; i < 2; ++i) {
    options.shard = {i, 2};
    shards.push_back(run_batch(m, options, CountingRunner{}));
  }
  EXPECT_FALSE(fs::exists(dir_ / "sharded" / "summary.json"));
  // A shard writing its summary beside `batch report` (which takes no lock) has only a temporary
  // file half-written: report never reads one.
  spit(dir_ / "sharded" / (".summary-1-of-2" + temporary_suffix() + ".json"), "{\"sequences\": [");
  const auto merged = merge_summary_files({dir_ / "sharded"});
  const auto whole = nlohmann::json::parse(slurp(dir_ / "whole" / "summary.json"));
  ASSERT_EQ(merged["sequences"].size(), 3u);
  for (int i = 0; i < 3; ++i)
    for (const char* key : {"name", "status", "frames", "outputs_digest", "fingerprint"})
      EXPECT_EQ(merged["sequences"][i][key], whole["sequences"][i][key]) << i << " " << key;
  EXPECT_EQ(combine_summaries({shards[0]})["missing_shards"], nlohmann::json::array({1}));
  EXPECT_THROW(combine_summaries({shards[0], shards[0]}), Error);
}

}  // namespace
}  // namespace hypotrack::batch
