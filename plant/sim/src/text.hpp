#pragma once
// Number formatting shared by the plant's messages.
#include <sstream>
#include <string>

namespace rwbc::plant_sim::detail {

// A number as the plant's error and warning messages print it (ostream's default format).
inline std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace rwbc::plant_sim::detail
