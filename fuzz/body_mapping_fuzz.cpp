// Body mapping files (model/body_model.hpp), YAML or JSON, against the CMU 01_01 skeleton (the
// cgspeed family, so the built-in cgspeed mapping in the seeds resolves every joint), read from
// the BVH target's seed: the file's hierarchy and two frames, quick to load under ASan.
#include "fuzz_target.hpp"
#include "hypotrack/io/bvh.hpp"
#include "hypotrack/model/body_model.hpp"

namespace {

const hypotrack::Skeleton& skeleton() {
  static const hypotrack::Skeleton s =
      hypotrack::read_bvh(std::string(HYPOTRACK_FUZZ_DIR) + "/corpus/bvh/seed_cmu_01_01_forward_jumps.bvh").skeleton;
  return s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto& s = skeleton();
  return hypotrack::fuzz::accept_or_error(
      data, size, [&](std::string_view text) { hypotrack::parse_body_mapping(s, text, "fuzz.yaml"); });
}
