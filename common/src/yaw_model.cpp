#include "helmtune/yaw_model.hpp"

#include <cmath>
#include <sstream>

namespace helmtune {

void YawModel::validate() const {
  auto require = [](bool ok, const char* name, double value, const char* allowed) {
    if (!ok) {
      std::ostringstream msg;
      msg << "yaw model: " << name << " must be " << allowed << ", got " << value;
      throw std::invalid_argument(msg.str());
    }
  };
  require(std::isfinite(inertia) && inertia > 0.0, "inertia", inertia, "finite and > 0");
  require(std::isfinite(quadratic_drag) && quadratic_drag >= 0.0, "quadratic_drag", quadratic_drag,
          "finite and >= 0");
  require(std::isfinite(linear_drag) && linear_drag >= 0.0, "linear_drag", linear_drag,
          "finite and >= 0");
  require(std::isfinite(bias_torque), "bias_torque", bias_torque, "finite");
}

}  // namespace helmtune
