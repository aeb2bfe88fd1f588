#pragma once
// A renderer's device failures: what a backend throws when its device fails (DeviceError, which
// FallbackRenderer recovers from) and the faults tests inject to make it fail (DeviceFaults,
// RendererOptions::faults; docs/hardening.md).
#include <cstddef>
#include <optional>
#include <string>

#include "hypotrack/util/error.hpp"

namespace hypotrack {

// The device, not the request, failed: another device, or another backend, may still render
// the request. A bad request is a plain Error.
class DeviceError : public Error {
public:
  DeviceError(const std::string& message, bool lost) : Error(message), lost_(lost) {}
  // The device was lost (VK_ERROR_DEVICE_LOST): a new one may work.
  bool lost() const { return lost_; }

private:
  bool lost_;
};

// Faults for the Vulkan backend to simulate, for tests only; the default injects none.
struct DeviceFaults {
  bool fail_creation = false;                             // creating the device fails
  std::optional<long> lost_after_submissions;             // every submission of a device after its first N reports the device lost
  std::optional<std::size_t> out_of_memory_above_items;   // a chunk of more than K items runs out of device memory
};

}  // namespace hypotrack
