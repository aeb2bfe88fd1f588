#pragma once
// Sets an environment variable for one scope (child processes started there inherit it), and
// unsets it when the scope ends, a failed assertion included.
#include <cstdlib>

namespace hypotrack::test {

class ScopedEnv {
public:
  ScopedEnv(const char* name, const char* value) : name_(name) { ::setenv(name, value, 1); }
  ~ScopedEnv() { ::unsetenv(name_); }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

private:
  const char* name_;
};

}  // namespace hypotrack::test
