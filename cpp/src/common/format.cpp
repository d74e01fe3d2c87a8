#include "hapticsim/common/format.hpp"

#include <sstream>

namespace hapticsim {

std::string Format(double value) {
  std::ostringstream os;
  os.precision(17);
  os << value;
  return os.str();
}

}  // namespace hapticsim
