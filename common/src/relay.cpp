#include "helmtune/relay.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace helmtune {

Relay::Relay(double output, double hysteresis) : output_(output), hysteresis_(hysteresis) {
  if (!(std::isfinite(output) && output > 0.0)) {
    std::ostringstream msg;
    msg << "relay output must be finite and > 0, got " << output;
    throw std::invalid_argument(msg.str());
  }
  if (!(std::isfinite(hysteresis) && hysteresis > 0.0)) {
    std::ostringstream msg;
    msg << "relay hysteresis must be finite and > 0, got " << hysteresis;
    throw std::invalid_argument(msg.str());
  }
}

void Relay::reset(double input) {
  state_ = input >= 0.0 ? 1 : -1;
  switched_ = false;
}

double Relay::update(double input) {
  switched_ = false;
  if (std::isfinite(input)) {
    if (state_ < 0 && input > hysteresis_) {
      state_ = 1;
      switched_ = true;
    } else if (state_ > 0 && input < -hysteresis_) {
      state_ = -1;
      switched_ = true;
    }
  }
  return value();
}

}  // namespace helmtune
