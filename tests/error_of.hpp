#pragma once
// A call's hypotrack::Error message, or "no error": for tests of one-line refusals.
#include <functional>
#include <string>

#include "hypotrack/util/error.hpp"

namespace hypotrack {

inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace hypotrack
