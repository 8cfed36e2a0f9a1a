// --config: the experiment form's prefill from the agent's configuration file.
#pragma once

#include <string>

#include "helmtune/ground/view_model.hpp"

namespace helmtune::ground {

// Sets relay_deg, hysteresis_deg, half_periods and time_limit_s of `config` from the file's
// "experiment" section; throws std::runtime_error naming the path and what is missing or wrong.
void read_agent_config(const std::string& path, ViewModelConfig& config);

}  // namespace helmtune::ground
