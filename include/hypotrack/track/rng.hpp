#pragma once
// The one seeded generator of a sequence: a 64-bit Mersenne Twister with its own
// uniform and normal draws, so the stream is the same on every standard library and the whole
// state is plain data that a checkpoint can save and restore exactly.
#include <cstdint>
#include <random>
#include <string>

namespace hypotrack {

class Rng {
public:
  explicit Rng(std::uint64_t seed = 1) : engine_(seed) {}

  double uniform();   // [0, 1), 53 random bits
  double normal();    // N(0, 1) by Box–Muller; draws exactly two uniforms, caches nothing
  std::uint64_t next() { return engine_(); }

  // The engine's whole state as text (the standard's stream format), and back; from_state
  // throws Error on text that is not such a state.
  std::string state() const;
  static Rng from_state(const std::string& text);

  bool operator==(const Rng&) const = default;

private:
  std::mt19937_64 engine_;
};

}  // namespace hypotrack
