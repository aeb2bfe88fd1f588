#pragma once
#include <filesystem>

namespace hypotrack {

// The sample data folder: $HYPOTRACK_DATA if set, else the source tree's data/ when it exists
// (a build tree), else the installed share/hypotrack.
std::filesystem::path data_dir();

}  // namespace hypotrack
