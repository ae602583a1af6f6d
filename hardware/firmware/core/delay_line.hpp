// N-sample delay line of the controller output: the plant's dead time L = N Δt made by the
// program, as in the lecture (ch. 2, 6, 13, 14) and sims.blocks.delay_step: the output is
// the input of N samples ago, 0 for the first N samples after clear(); N = 0 passes through.
//
// O(1) per sample and O(1) to clear (the ISR calls both): clear() only forgets what the
// buffer holds, the "filled" flag then returns 0 until every slot has been rewritten, so
// nothing from before the clear can ever come out.
#pragma once

#include <cstddef>
#include <cstdint>

#include "protocol.hpp"

namespace cl {

class DelayLine {
 public:
  static constexpr size_t kCapacity = kMaxOutputDelay;

  // false (nothing changed) if n > kCapacity; otherwise sets N and clears.
  bool set_length(size_t n) {
    if (n > kCapacity) return false;
    n_ = n;
    clear();
    return true;
  }
  size_t length() const { return n_; }
  void clear() {
    head_ = 0;
    filled_ = false;
  }
  // true when no sample pushed since the last clear() can come out
  bool empty() const { return head_ == 0 && !filled_; }

  // Push v, return v delayed by N samples (sims.blocks.delay_step).
  double step(double v) {
    if (n_ == 0) return v;
    double out = filled_ ? buf_[head_] : 0.0;
    buf_[head_] = v;
    if (++head_ >= n_) {
      head_ = 0;
      filled_ = true;
    }
    return out;
  }

 private:
  double buf_[kCapacity] = {};
  size_t n_ = 0, head_ = 0;
  bool filled_ = false;
};

}  // namespace cl
