#include "hypotrack/track/rng.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

#include "hypotrack/util/error.hpp"

namespace hypotrack {

double Rng::uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

double Rng::normal() {
  const double u1 = 1.0 - uniform();   // (0, 1]: the log stays finite
  const double u2 = uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

std::string Rng::state() const {
  std::ostringstream s;
  s << engine_;
  return s.str();
}

Rng Rng::from_state(const std::string& text) {
  Rng rng;
  std::istringstream s(text);
  s >> rng.engine_;
  if (!s) throw Error("rng state: not a mt19937_64 state");
  s >> std::ws;
  if (!s.eof()) throw Error("rng state: trailing text after the mt19937_64 state");
  return rng;
}

}  // namespace hypotrack
