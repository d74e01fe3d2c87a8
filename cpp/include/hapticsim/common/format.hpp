// Number formatting for error messages.
#pragma once

#include <string>

namespace hapticsim {

// `value` with 17 significant digits (round-trips a double), as error messages print it: the user
// sees the exact value that was refused, not a rounded one that would look valid.
std::string Format(double value);

}  // namespace hapticsim
