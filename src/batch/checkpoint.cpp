#include "hypotrack/batch/checkpoint.hpp"

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <fmt/format.h>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <optional>

#include "hypotrack/batch/sha256.hpp"
#include "hypotrack/util/atomic_file.hpp"
#include "hypotrack/util/error.hpp"
#include "hypotrack/util/text_file.hpp"

// Header-only (inlined here): nothing to link, and the fuzz build's copy of this file needs nothing more.
#define XXH_INLINE_ALL
#include <xxhash.h>

namespace hypotrack::batch {
namespace fs = std::filesystem;
namespace {

constexpr std::size_t k_head_bytes = 1 << 20;
constexpr std::string_view k_trailer = "#xxh3-128 ";
constexpr std::string_view k_sha256_trailer = "#sha256 ";   // what files had before XXH3: still read

}  // namespace

nlohmann::json fingerprint_file(const fs::path& path) {
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec) fail_at(path, 0, "cannot read: " + ec.message());
  const auto mtime = fs::last_write_time(path, ec);
  std::ifstream in(path, std::ios::binary);
  if (ec || !in) fail_at(path, 0, "cannot read");
  std::string head(std::min<std::uintmax_t>(size, k_head_bytes), '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  if (static_cast<std::size_t>(in.gcount()) != head.size()) fail_at(path, 0, "cannot read");
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(mtime.time_since_epoch()).count();
  return {{"path", path.string()}, {"size", size}, {"mtime_ns", ns}, {"head_sha256", sha256_hex(head)}};
}

std::string sequence_fingerprint(const SequenceSpec& spec, const std::string& runner_id, nlohmann::json* inputs) {
  auto files = nlohmann::json::array();
  for (const auto& v : spec.videos) files.push_back(fingerprint_file(v));
  files.push_back(fingerprint_file(spec.calib));
  if (!spec.init_file.empty()) files.push_back(fingerprint_file(spec.init_file));
  if (spec.skeleton) files.push_back(fingerprint_file(*spec.skeleton));
  if (spec.truth) files.push_back(fingerprint_file(*spec.truth));
  for (const auto& f : spec.more_inputs) files.push_back(fingerprint_file(f));
  const nlohmann::json all = {{"runner", runner_id},        {"inputs", files},
                              {"frames", spec.frames.to_string()}, {"init_frame", spec.init_frame},
                              {"options", spec.options}};
  if (inputs) *inputs = files;
  return sha256_hex(all.dump());
}

struct Xxh128::State {
  XXH3_state_t xxh;
};

Xxh128::Xxh128() : state_(std::make_unique<State>()) { XXH3_128bits_reset(&state_->xxh); }
Xxh128::~Xxh128() = default;

void Xxh128::update(const void* data, std::size_t size) { XXH3_128bits_update(&state_->xxh, data, size); }

std::string Xxh128::hex() const {
  XXH128_canonical_t canonical;
  XXH128_canonicalFromHash(&canonical, XXH3_128bits_digest(&state_->xxh));
  std::string out;
  for (const unsigned char byte : canonical.digest) out += fmt::format("{:02x}", byte);
  return out;
}

void write_checksummed(const fs::path& path, std::span<const std::string_view> parts) {
  Xxh128 sum;
  for (const auto part : parts) sum.update(part);
  sum.update("\n");
  const std::string trailer = "\n" + std::string(k_trailer) + sum.hex() + "\n";
  std::vector<std::string_view> all(parts.begin(), parts.end());
  all.emplace_back(trailer);
  // The fault point half-way: a kill "during the write" leaves a cut temporary file behind,
  // which the rename-into-place keeps from ever being read.
  write_parts_atomic(path, all, [] { fault_point("checkpoint-write"); });
}

void write_checksummed(const fs::path& path, const std::string& body) {
  const std::string_view part(body);
  write_checksummed(path, std::span(&part, 1));
}

std::optional<std::string> read_checksummed(const fs::path& path, std::string& why) {
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(path, ec))) {
    why = "missing";
    return std::nullopt;
  }
  std::string text;
  try {
    text = read_binary_file(path, text_kind::kCheckpoint);
  } catch (const Error& e) {   // not a file, too large, a first line past the cap
    why = e.what();
    return std::nullopt;
  }
  // The trailer: "\n#xxh3-128 <32 hex>\n", or the older "\n#sha256 <64 hex>\n". Where it starts, or npos.
  const auto trailer_at = [&](std::string_view trailer, std::size_t digits) {
    const std::size_t n = trailer.size() + digits + 1;
    return text.size() > n && text.compare(text.size() - n, trailer.size(), trailer) == 0 && text[text.size() - n - 1] == '\n' &&
                   text.back() == '\n'
               ? text.size() - n
               : std::string::npos;
  };
  const bool sha256 = trailer_at(k_sha256_trailer, 64) != std::string::npos;
  const auto trailer = sha256 ? k_sha256_trailer : k_trailer;
  const std::size_t digits = sha256 ? 64 : 32;
  const auto at = trailer_at(trailer, digits);
  if (at == std::string::npos) {
    why = "no checksum line (cut short)";
    return std::nullopt;
  }
  const std::string digest = text.substr(at + trailer.size(), digits);
  text.resize(at - 1);   // the body, less the newline before the trailer (both checksummed)
  const auto digest_of = [&](auto sum) {
    sum.update(text);
    sum.update("\n");
    return sum.hex();
  };
  if (digest != (sha256 ? digest_of(Sha256()) : digest_of(Xxh128()))) {
    why = "checksum mismatch";
    return std::nullopt;
  }
  return text;
}

// A checkpoint file's body: the envelope as one line of JSON in which every binary value
// (the appearance model) and every {"$ref": i} (the background models, in the runner's memory)
// is replaced by {"$blob": [offset, size]} into what follows the line, then those bytes as they
// are (none: no newline either). `head -1` shows the JSON; a blob costs no number-to-text
// conversion per float, and a referenced one not even a copy.
struct PackedCheckpoint {
  std::string line;
  std::vector<nlohmann::json::binary_t> owned;   // the binary values, moved out of the envelope
  std::vector<std::string_view> blobs;          // every blob's bytes, in file order
  // What write_checksummed writes: the line, then (with blobs) a newline and the blobs.
  std::vector<std::string_view> parts() const {
    std::vector<std::string_view> out{line};
    if (!blobs.empty()) out.emplace_back("\n");
    out.insert(out.end(), blobs.begin(), blobs.end());
    return out;
  }
};

PackedCheckpoint pack_checkpoint(nlohmann::json envelope, std::span<const BlobParts> refs) {
  PackedCheckpoint packed;
  // Moved binaries must not move again once viewed: reserve for every binary value there is.
  std::size_t binaries = 0;
  const std::function<void(const nlohmann::json&)> count = [&](const nlohmann::json& j) {
    if (j.is_binary()) ++binaries;
    else if (j.is_structured())
      for (const auto& child : j) count(child);
  };
  count(envelope);
  packed.owned.reserve(binaries);
  std::size_t offset = 0;
  const auto bytes = [](const std::uint8_t* p, std::size_t n) { return std::string_view(reinterpret_cast<const char*>(p), n); };
  const std::function<void(nlohmann::json&)> extract = [&](nlohmann::json& j) {
    std::size_t size = 0;
    if (j.is_binary()) {
      packed.owned.push_back(std::move(j.get_binary()));
      size = packed.owned.back().size();
      packed.blobs.push_back(bytes(packed.owned.back().data(), size));
    } else if (j.is_object() && j.size() == 1 && j.contains("$ref")) {
      const auto i = j["$ref"].get<std::size_t>();
      if (i >= refs.size()) throw Error(fmt::format("checkpoint state: $ref {} of {} blobs", i, refs.size()));
      for (const auto part : refs[i]) {
        packed.blobs.push_back(bytes(part.data(), part.size()));
        size += part.size();
      }
    } else {
      if (j.is_structured())
        for (auto& child : j) extract(child);
      return;
    }
    j = {{"$blob", {offset, size}}};
    offset += size;
  };
  extract(envelope);
  packed.line = envelope.dump();
  return packed;
}

nlohmann::json unpack_checkpoint(std::string_view body) {
  const auto line_end = body.find('\n');   // none: JSON alone, no blobs
  auto envelope = nlohmann::json::parse(body.substr(0, line_end));
  const auto blobs = line_end == std::string_view::npos ? std::string_view() : body.substr(line_end + 1);
  std::size_t used = 0;
  const std::function<void(nlohmann::json&)> insert = [&](nlohmann::json& j) {
    if (j.is_object() && j.size() == 1 && j.contains("$blob")) {
      const auto offset = j["$blob"].at(0).get<std::size_t>(), size = j["$blob"].at(1).get<std::size_t>();
      if (offset > blobs.size() || size > blobs.size() - offset) throw Error("a blob lies past the end of the file");
      const auto* p = reinterpret_cast<const std::uint8_t*>(blobs.data() + offset);
      j = nlohmann::json::binary({p, p + size});
      used += size;
    } else if (j.is_structured()) {
      for (auto& child : j) insert(child);
    }
  };
  insert(envelope);
  if (used != blobs.size()) throw Error(fmt::format("{} bytes of blobs, {} referenced", blobs.size(), used));
  return envelope;
}

nlohmann::json snapshot_files(const fs::path& dir) {
  auto out = nlohmann::json::object();
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out[fs::relative(e.path(), dir).generic_string()] = e.file_size();
  return out;
}

bool restore_files(const fs::path& dir, const nlohmann::json& snapshot, std::string& why) {
  if (!snapshot.is_object()) {
    why = "the file list is not an object";
    return false;
  }
  for (const auto& [name, size] : snapshot.items()) {
    // A name that leaves `dir` (absolute, "..") would truncate or remove a file outside it.
    const fs::path rel(name);
    if (name.empty() || rel.is_absolute() || rel.has_root_name() ||
        std::any_of(rel.begin(), rel.end(), [](const fs::path& part) { return part == ".." || part == "."; })) {
      why = fmt::format("output name '{}' is not a path inside the output folder", name);
      return false;
    }
    if (!size.is_number_unsigned()) {
      why = fmt::format("output {} has no size", name);
      return false;
    }
  }
  for (const auto& [name, size] : snapshot.items()) {
    std::error_code ec;
    const auto have = fs::file_size(dir / name, ec);
    if (ec || have < size.get<std::uintmax_t>()) {
      why = ec ? fmt::format("output {} is missing", name) : fmt::format("output {} is shorter than at the checkpoint", name);
      return false;
    }
  }
  std::vector<fs::path> extra;
  std::error_code ec;
  if (fs::is_directory(dir, ec))
    for (const auto& e : fs::recursive_directory_iterator(dir))
      if (e.is_regular_file() && !snapshot.contains(fs::relative(e.path(), dir).generic_string())) extra.push_back(e.path());
  for (const auto& p : extra) fs::remove(p);
  for (const auto& [name, size] : snapshot.items()) fs::resize_file(dir / name, size.get<std::uintmax_t>());
  return true;
}

bool resumable(const nlohmann::json& envelope, const std::string& fingerprint, const fs::path& work, std::string& why) {
  if (!envelope.is_object() || !envelope.contains("fingerprint") || envelope["fingerprint"] != fingerprint) {
    why = "inputs changed since";
    return false;
  }
  const auto next = envelope.find("next_frame");
  const auto intervals = envelope.find("intervals");
  if (next == envelope.end() || !next->is_number_integer() || next->get<std::int64_t>() < 0 ||
      next->get<std::int64_t>() > std::numeric_limits<int>::max() || !envelope.contains("state") ||
      !envelope.contains("files") || intervals == envelope.end() || !intervals->is_array() ||
      !std::all_of(intervals->begin(), intervals->end(), [](const nlohmann::json& iv) {
        // [frames, seconds, RSS MiB] per checkpoint interval
        return iv.is_array() && iv.size() == 3 &&
               std::all_of(iv.begin(), iv.end(), [](const nlohmann::json& x) { return x.is_number(); });
      })) {
    why = "not a checkpoint (next_frame, state, files or intervals missing or malformed)";
    return false;
  }
  return restore_files(work, envelope["files"], why);
}

std::vector<std::pair<int, fs::path>> CheckpointStore::files() const {
  std::vector<std::pair<int, fs::path>> out;
  std::error_code ec;
  if (!fs::is_directory(dir_, ec)) return out;
  for (const auto& e : fs::directory_iterator(dir_)) {
    const auto name = e.path().filename().string();
    if (name.size() == 22 && name.starts_with("checkpoint-") && name.ends_with(".json"))
      out.emplace_back(std::atoi(name.c_str() + 11), e.path());
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  return out;
}

std::uintmax_t CheckpointStore::write(nlohmann::json envelope, std::span<const BlobParts> blobs) {
  create_output_folder(dir_);
  const auto existing = files();
  const int next = existing.empty() ? 1 : existing.front().first + 1;
  const auto path = dir_ / fmt::format("checkpoint-{:06}.json", next);
  const auto packed = pack_checkpoint(std::move(envelope), blobs);
  write_checksummed(path, packed.parts());
  for (std::size_t i = 1; i < existing.size(); ++i) fs::remove(existing[i].second);
  return fs::file_size(path);
}

std::optional<CheckpointStore::Loaded> CheckpointStore::newest_usable(
    const std::function<bool(const nlohmann::json&, std::string& why)>& usable, std::vector<std::string>& notes) const {
  for (const auto& [number, path] : files()) {
    std::string why;
    const auto body = read_checksummed(path, why);
    if (body) {
      try {
        auto envelope = unpack_checkpoint(*body);
        if (usable(envelope, why)) return Loaded{std::move(envelope), path};
      } catch (const std::exception& e) {   // nlohmann's or the blobs' Error
        why = e.what();
      }
    }
    notes.push_back(path.filename().string() + ": " + why);
  }
  return std::nullopt;
}

void CheckpointStore::clear() const {
  for (const auto& [number, path] : files()) fs::remove(path);
}

namespace {
struct Fault {
  std::string name;
  int at = 0;
  bool stop = false;
};
std::optional<Fault> g_fault;
std::mutex g_fault_mutex;
}  // namespace

void set_fault(std::string_view spec) {
  Fault f;
  std::string_view s = spec;
  f.stop = s.ends_with(":stop");
  if (f.stop) s.remove_suffix(5);
  const auto colon = s.rfind(':');
  const auto [end, ec] = colon == std::string_view::npos ? std::from_chars(s.data(), s.data(), f.at)
                                                          : std::from_chars(s.data() + colon + 1, s.data() + s.size(), f.at);
  if (colon == std::string_view::npos || colon == 0 || ec != std::errc() || end != s.data() + s.size() || f.at < 1)
    throw Error(fmt::format("--fault '{}': expected NAME:N or NAME:N:stop (N from 1)", spec));
  f.name = std::string(s.substr(0, colon));
  const std::lock_guard lock(g_fault_mutex);
  g_fault = std::move(f);
}

void fault_point(std::string_view name) {
  static std::map<std::string, int, std::less<>> hits;
  const std::lock_guard lock(g_fault_mutex);
  if (!g_fault || g_fault->name != name) return;
  if (++hits[std::string(name)] == g_fault->at) std::raise(g_fault->stop ? SIGSTOP : SIGKILL);
}

}  // namespace hypotrack::batch
