#include "hypotrack/model/auto_mapping.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <iostream>

#include "hypotrack/io/bvh.hpp"
#include "hypotrack/model/body_model.hpp"
#include "hypotrack/util/error.hpp"

namespace hypotrack {
namespace {

namespace fs = std::filesystem;

TEST(AutoMappingDebug, Print) {
  std::vector<fs::path> files;
  for (const char* f : {"cmu_01_01_forward_jumps.bvh", "cmu_131_01_start_walk_stop.bvh", "cmu_60_12_salsa_lead_scaled.bvh", "cmu_02_01_walk_iclone.bvh"})
    files.push_back(fs::path(HYPOTRACK_DATA_DIR) / "mocap" / f);
  for (const char* f : {"dataset-1_bye_normal_001.bvh", "dataset-1_kick_normal_001.bvh"})
    files.push_back(fs::path(HYPOTRACK_SHARED_DATA) / "mocap" / "bandai" / f);
  for (const auto& file : files) {
    BvhFile b = read_bvh(file);
    std::string t = auto_body_mapping(b.skeleton, b.motion.values);
    std::cout << "==== " << file << " scale " << b.skeleton.units.scale << " stature "
              << figure_stature(b.skeleton, b.motion.values, b.skeleton.units.rotation) * b.skeleton.units.scale << "\n" << t;
    BodyModel m = parse_body_mapping(b.skeleton, t, "auto");
    std::string fam = detect_skeleton_family(b.skeleton);
    if (fam != "auto") {
      BodyModel bi = build_body_model(b.skeleton);
      for (int f : {0, b.motion.frame_count / 2, b.motion.frame_count - 1}) {
        auto a = humaneva_markers(b.skeleton, m, b.motion.frame(f));
        auto c = humaneva_markers(b.skeleton, bi, b.motion.frame(f));
        std::cout << "frame " << f << ":";
        for (size_t k = 0; k < a.size(); ++k) std::cout << " " << humaneva_marker_names()[k] << "=" << glm::length(a[k] - c[k]);
        std::cout << "\n";
      }
    } else {
      auto mk = humaneva_markers(b.skeleton, m, b.motion.frame(0));
      for (size_t k = 0; k < mk.size(); ++k) std::cout << humaneva_marker_names()[k] << " " << mk[k].x << " " << mk[k].y << " " << mk[k].z << "\n";
    }
  }
}

}  // namespace
}  // namespace hypotrack
