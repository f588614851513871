#include "rwbc/core/common/params.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace rwbc::core {

const std::array<ParamInfo, kNumParams>& ParameterTable() noexcept {
  static const std::array<ParamInfo, kNumParams> table{{
#define RWBC_PARAM_INFO(id, name, unit, lo, hi, def, desc) \
  ParamInfo{ParamId::id, name, unit, lo, hi, def, desc},
      RWBC_CONTROLLER_PARAMETERS(RWBC_PARAM_INFO)
#undef RWBC_PARAM_INFO
  }};
  return table;
}

const ParamInfo& Info(ParamId id) noexcept {
  return ParameterTable()[static_cast<std::size_t>(id)];
}

std::optional<ParamId> FindParameter(std::string_view name) noexcept {
  for (const ParamInfo& info : ParameterTable()) {
    if (info.name == name) return info.id;
  }
  return std::nullopt;
}

ParameterSet ParameterSet::Defaults() noexcept {
  ParameterSet set;
  for (const ParamInfo& info : ParameterTable()) set[info.id] = info.default_value;
  return set;
}

namespace {

std::optional<ParamError> CheckValue(const ParamInfo& info, double value) {
  if (!std::isfinite(value)) {
    std::ostringstream reason;
    reason << "value " << value << " is not finite";
    return ParamError{std::string(info.name), reason.str()};
  }
  if (value < info.min || value > info.max) {
    std::ostringstream reason;
    reason << "value " << value << " " << info.unit << " is outside [" << info.min << ", "
           << info.max << "] " << info.unit;
    return ParamError{std::string(info.name), reason.str()};
  }
  return std::nullopt;
}

}  // namespace

std::optional<ParamError> CheckRanges(const ParameterSet& set) {
  for (const ParamInfo& info : ParameterTable()) {
    if (auto error = CheckValue(info, set[info.id])) return error;
  }
  return std::nullopt;
}

std::optional<ParamError> SetByName(ParameterSet& set, std::string_view name, double value) {
  const std::optional<ParamId> id = FindParameter(name);
  if (!id) return ParamError{std::string(name), "unknown parameter name"};
  if (auto error = CheckValue(Info(*id), value)) return error;
  set[*id] = value;
  return std::nullopt;
}

std::optional<ParamError> RampedParameters::Request(const ParameterSet& target, double t_now,
                                                    double ramp_time) {
  if (!std::isfinite(ramp_time) || ramp_time < 0.0) {
    std::ostringstream reason;
    reason << "ramp time " << ramp_time << " s must be finite and >= 0";
    return ParamError{"ramp_time", reason.str()};
  }
  if (auto error = CheckRanges(target)) return error;
  // Each parameter whose target changes ramps from its value now; the others go on with the
  // ramp they are on (a task switched off during a long gain ramp does not cut that ramp short,
  // and a gain update does not cut short the ramp into gravity compensation).
  ParameterSet now;
  Evaluate(t_now, now);
  for (std::size_t i = 0; i < kNumParams; ++i) {
    if (target.values[i] == to_.values[i]) continue;
    from_.values[i] = now.values[i];
    to_.values[i] = target.values[i];
    t0_[i] = t_now;
    duration_[i] = ramp_time;
  }
  return std::nullopt;
}

void RampedParameters::Evaluate(double t, ParameterSet& out) const noexcept {
  for (std::size_t i = 0; i < kNumParams; ++i) {
    const double d = duration_[i];
    if (d <= 0.0 || t >= t0_[i] + d) {
      out.values[i] = to_.values[i];
    } else {
      const double s = std::clamp((t - t0_[i]) / d, 0.0, 1.0);
      out.values[i] = from_.values[i] + s * (to_.values[i] - from_.values[i]);
    }
  }
}

bool RampedParameters::Ramping(double t) const noexcept {
  for (std::size_t i = 0; i < kNumParams; ++i) {
    if (t < t0_[i] + duration_[i]) return true;
  }
  return false;
}

}  // namespace rwbc::core
