#pragma once
// A batch manifest (YAML or JSON, docs/batch.md):
//   defaults: {track options}
//   sequences:
//     - name: walk_a            # outputs in <out>/walk_a/
//       videos: [cam1.avi, cam2.avi]
//       calib: calib.yaml
//       init: walk.bvh:0        # FILE.bvh:FRAME or a pose .json; optional: found by init on the first frame
//       skeleton: walk.bvh      # optional (without init: init keeps its lengths)
//       frames: "0:400:1"       # A:B[:STEP], optional (default: every frame)
//       truth: walk_a/          # optional ground truth: a synth folder, a markers .jsonl or a .bvh
//       options: {track options overriding the defaults}
// Everything is validated when read; every error names the manifest, the sequence and the key
// ("m.yaml: sequences[2] (walk_b).videos[0]: file not found: ..."). Relative paths are
// relative to the manifest's folder.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

#include "hypotrack/batch/sequence_runner.hpp"

namespace hypotrack::batch {

struct Manifest {
  std::filesystem::path path;                      // absolute
  nlohmann::json defaults = nlohmann::json::object();
  std::vector<SequenceSpec> sequences;             // in manifest order; out_dir left empty
};

Manifest read_manifest(const std::filesystem::path& path);
// `text` as the content of a file at `path` (.json parses as JSON, anything else as YAML).
Manifest parse_manifest(const std::string& text, const std::filesystem::path& path);

}  // namespace hypotrack::batch
