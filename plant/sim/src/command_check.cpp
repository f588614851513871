#include "command_check.hpp"

#include <cmath>

#include "text.hpp"

namespace rwbc::plant_sim::detail {
namespace {

std::string SizeError(const char* field, Eigen::Index got, Eigen::Index expected) {
  return std::string(field) + " has size " + std::to_string(got) + ", expected " +
         std::to_string(expected);
}

// "<field>[i] is <value>" for the first non-finite entry of v, or empty.
std::string FirstNonFinite(const char* field, const Eigen::Ref<const Eigen::VectorXd>& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i]))
      return std::string(field) + "[" + std::to_string(i) + "] is " + Num(v[i]);
  }
  return {};
}

}  // namespace

std::string CheckCommand(const ActuatorInput& in, const std::vector<std::string>& joint_names,
                         Eigen::Index n_position, Eigen::Index n_legs) {
  const auto n = static_cast<Eigen::Index>(joint_names.size());
  if (in.tau.size() != n) return SizeError("tau", in.tau.size(), n);
  if (in.position.size() != n_position) {
    return SizeError("position", in.position.size(), n_position);
  }
  if (in.leg_velocity.size() != n_legs) {
    return SizeError("leg_velocity", in.leg_velocity.size(), n_legs);
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!std::isfinite(in.tau[i])) {
      return "tau[" + std::to_string(i) + "] (" + joint_names[static_cast<std::size_t>(i)] +
             ") is " + Num(in.tau[i]);
    }
  }
  std::string error = FirstNonFinite("position", in.position);
  if (error.empty()) error = FirstNonFinite("leg_velocity", in.leg_velocity);
  if (error.empty()) error = FirstNonFinite("base_velocity", in.base_velocity);
  return error;
}

}  // namespace rwbc::plant_sim::detail
