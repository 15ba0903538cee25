// Holds the caller's floating-point environment (trap masks included) for a scope: the peer
// kernels run library code (VolPack, OpenVDB) that may raise exceptions the harness traps.
#pragma once
#include <cfenv>

namespace drc {

class FpHold {
 public:
  FpHold() { std::feholdexcept(&env_); }
  ~FpHold() { std::fesetenv(&env_); }
  FpHold(const FpHold&) = delete;
  FpHold& operator=(const FpHold&) = delete;

 private:
  std::fenv_t env_;
};

}  // namespace drc
