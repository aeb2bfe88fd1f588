#include "hypotrack/render/fallback_renderer.hpp"

#include <iostream>
#include <utility>

namespace hypotrack {

FallbackRenderer::FallbackRenderer(RendererFactory primary, RendererFactory fallback)
    : primary_factory_(std::move(primary)), fallback_factory_(std::move(fallback)) {
  start_primary("");
}

void FallbackRenderer::render(const BatchRequest& request, BatchResult& result) {
  if (primary_) {
    try {
      primary_->render(request, result);
      return;
    } catch (const DeviceError& e) {
      if (!e.lost() || recreated_) {
        fall_back((recreated_ ? "after recreating the device: " : "") + std::string(e.what()));
      } else {
        recreated_ = true;
        std::cerr << "hypotrack: " << primary_factory_.name << " device lost (" << e.what() << "); recreating it once\n";
        retire();
        start_primary("after recreating the device: ");
        render(request, result);   // on the new device, or the fallback when it could not be made
        return;
      }
    }
  }
  fallback_->render(request, result);
}

std::vector<std::string> FallbackRenderer::validation_messages() const {
  std::vector<std::string> out = retired_messages_;
  if (primary_) {
    const std::vector<std::string> now = primary_->validation_messages();
    out.insert(out.end(), now.begin(), now.end());
  }
  return out;
}

void FallbackRenderer::start_primary(std::string_view context) {
  try {
    primary_ = primary_factory_.make();
  } catch (const Error& e) {
    fall_back(std::string(context) + e.what());
  }
}

void FallbackRenderer::retire() {
  if (!primary_) return;
  const std::vector<std::string> now = primary_->validation_messages();
  retired_messages_.insert(retired_messages_.end(), now.begin(), now.end());
  primary_.reset();
}

void FallbackRenderer::fall_back(std::string_view why) {
  retire();
  std::cerr << "hypotrack: " << primary_factory_.name << " renderer unavailable (" << why << "); falling back to the "
            << fallback_factory_.name << " renderer\n";
  fallback_ = fallback_factory_.make();
}

}  // namespace hypotrack
