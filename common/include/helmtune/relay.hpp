// Relay with hysteresis (Section 1.2): output +C when the input rises above +x_a, -C when it
// falls below -x_a, unchanged in between. Here the input is the heading error about the
// reference held when the experiment starts, and the output a rudder angle (C = n^2 delta).
#pragma once

namespace helmtune {

class Relay {
 public:
  Relay(double output, double hysteresis);  // both > 0; throws std::invalid_argument

  // Starts in the state that pushes the input back towards zero (+ for input >= 0).
  void reset(double input);
  // Returns the output after this input; `switched()` tells whether it changed.
  double update(double input);

  int state() const { return state_; }  // +1 high, -1 low
  bool switched() const { return switched_; }
  double output() const { return output_; }
  double hysteresis() const { return hysteresis_; }
  double value() const { return state_ * output_; }

 private:
  double output_;
  double hysteresis_;
  int state_ = 1;
  bool switched_ = false;
};

}  // namespace helmtune
