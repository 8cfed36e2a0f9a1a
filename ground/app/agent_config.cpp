#include "agent_config.hpp"

#include <fstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace helmtune::ground {

void read_agent_config(const std::string& path, ViewModelConfig& config) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(path + ": not JSON: " + e.what());
  }
  auto number = [&](const char* key) {
    const nlohmann::json* experiment =
        j.is_object() && j.contains("experiment") ? &j.at("experiment") : nullptr;
    if (experiment == nullptr || !experiment->is_object() || !experiment->contains(key)) {
      throw std::runtime_error(path + ": missing key experiment." + key);
    }
    const nlohmann::json& v = experiment->at(key);
    if (!v.is_number()) throw std::runtime_error(path + ": experiment." + key + " is not a number");
    return v.get<double>();
  };
  config.relay_deg = number("relay_deg");
  config.hysteresis_deg = number("hysteresis_deg");
  const double half_periods = number("consistent_measurements");
  if (half_periods < 1.0 || half_periods > 1000.0) {
    throw std::runtime_error(path + ": experiment.consistent_measurements out of range");
  }
  config.half_periods = static_cast<int>(half_periods);
  config.time_limit_s = number("time_limit_s");
}

}  // namespace helmtune::ground
