#include "helmtune/ground/command_resender.hpp"

#include <algorithm>
#include <sstream>
#include <stdexcept>
#include <string>

namespace helmtune::ground {
namespace {

std::string text(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

}  // namespace

void check_config(const CommandResenderConfig& config) {
  if (!std::isfinite(config.resend_period_s) || config.resend_period_s <= 0.0) {
    throw std::invalid_argument("command resender: resend_period_s must be finite and > 0, got " +
                                text(config.resend_period_s));
  }
  if (!std::isfinite(config.resend_for_s) || config.resend_for_s < 0.0) {
    throw std::invalid_argument("command resender: resend_for_s must be finite and >= 0, got " +
                                text(config.resend_for_s));
  }
  if (config.remembered_acks < 1) {
    throw std::invalid_argument("command resender: remembered_acks must be >= 1, got 0");
  }
}

AcknowledgedIds::AcknowledgedIds(std::size_t capacity) : capacity_(capacity) {
  if (capacity_ < 1) {
    throw std::invalid_argument("acknowledged ids: capacity must be >= 1, got 0");
  }
}

bool AcknowledgedIds::insert(std::uint64_t command_id) {
  if (contains(command_id)) return false;
  ids_.push_back(command_id);
  if (ids_.size() > capacity_) ids_.pop_front();
  return true;
}

bool AcknowledgedIds::contains(std::uint64_t command_id) const {
  return std::find(ids_.begin(), ids_.end(), command_id) != ids_.end();
}

}  // namespace helmtune::ground
