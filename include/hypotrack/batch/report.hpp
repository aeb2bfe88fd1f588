#pragma once
// Batch summaries: shard summaries merged into one, and the HTML report (a table, and per
// sequence inline-SVG plots of frames/s along the sequence and, with ground truth, its error).
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace hypotrack::batch {

// One summary from shard summaries of the same manifest and runner: sequences in manifest
// order, counts and totals recomputed. Throws Error for summaries of different batches or a
// shard given twice; a missing shard is listed under "missing_shards".
nlohmann::json combine_summaries(const std::vector<nlohmann::json>& shards);
// combine_summaries over every summary-*-of-*.json in `dirs`; throws Error when there is none.
nlohmann::json merge_summary_files(const std::vector<std::filesystem::path>& dirs);

std::string html_report(const nlohmann::json& summary);
// <dir>/summary.json and <dir>/report.html, each written temp-then-rename.
void write_report(const std::filesystem::path& dir, const nlohmann::json& summary);

}  // namespace hypotrack::batch
