// Batch manifests (batch/manifest.hpp), YAML or JSON (an input starting with '{' is read as
// JSON), as if they lay in data/batch/, so the example's relative paths (videos, calibrations,
// BVH inits) resolve to real files and the parser gets past its file checks.
#include "fuzz_target.hpp"
#include "hypotrack/batch/manifest.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return hypotrack::fuzz::accept_or_error(data, size, [](std::string_view text) {
    const std::string dir = std::string(HYPOTRACK_FUZZ_DIR) + "/../data/batch/";
    hypotrack::batch::parse_manifest(std::string(text), dir + (text.starts_with('{') ? "fuzz.json" : "fuzz.yaml"));
  });
}
