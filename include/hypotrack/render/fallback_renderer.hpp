#pragma once
// A renderer that runs on a primary backend while its device works and on a fallback backend
// after (docs/rendering.md §6): the Vulkan renderer with Embree behind it. The primary is made
// by its factory; when making it fails, or a render fails with a DeviceError, the fallback takes
// over for good, saying so once on stderr. A lost device is made afresh once and the batch
// retried; a second loss falls back. Any other Error (a bad request) reaches the caller.
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "hypotrack/render/renderer.hpp"

namespace hypotrack {

struct RendererFactory {
  std::string name;   // in the messages: "Vulkan", "Embree"
  std::function<std::unique_ptr<Renderer>()> make;
};

class FallbackRenderer final : public Renderer {
public:
  FallbackRenderer(RendererFactory primary, RendererFactory fallback);

  std::string_view backend() const override { return current().backend(); }
  std::string device() const override { return current().device(); }
  void render(const BatchRequest& request, BatchResult& result) override;
  // The primary's messages, those of the primaries it retired included.
  std::vector<std::string> validation_messages() const override;

  const Renderer* primary() const { return primary_.get(); }   // null once fallen back

private:
  const Renderer& current() const { return primary_ ? *primary_ : *fallback_; }
  void start_primary(std::string_view context);   // falls back when making it fails
  void retire();
  void fall_back(std::string_view why);

  RendererFactory primary_factory_, fallback_factory_;
  std::unique_ptr<Renderer> primary_, fallback_;
  bool recreated_ = false;
  std::vector<std::string> retired_messages_;
};

}  // namespace hypotrack
