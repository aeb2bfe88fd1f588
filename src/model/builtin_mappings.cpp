// The built-in body mappings, embedded so that a fresh install needs no data files. Each text
// is the file data/body/<file_name>, embedded by cmake/EmbedData.cmake; users copy and
// edit those files, and both go through the same parser (parse_body_mapping).
#include <array>

#include "body_mappings.h"

#include "hypotrack/model/body_model.hpp"

namespace hypotrack {
namespace {

constexpr std::array<BuiltinMapping, 4> kBuiltins = {{
    {"cgspeed", "cgspeed.yaml", embedded::mapping_cgspeed},
    {"3dsmax", "3dsmax.yaml", embedded::mapping_3dsmax},
    {"secondlife", "secondlife.yaml", embedded::mapping_secondlife},
    {"ccbase", "ccbase.yaml", embedded::mapping_ccbase},
}};

}  // namespace

std::span<const BuiltinMapping> builtin_mappings() { return kBuiltins; }

}  // namespace hypotrack
