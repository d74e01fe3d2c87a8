// The hapticsim._core extension module: registration only. std::invalid_argument raised by the
// core reaches Python as ValueError (pybind11's default translation).
#include <pybind11/pybind11.h>

#include "bindings.hpp"

PYBIND11_MODULE(_core, m) {
  m.doc() = "hapticsim C++ core: pipe geometry, FCL contacts, Bullet ray casting, Eq. 1-11 force model.";
  m.attr("__version__") = HAPTICSIM_VERSION;
  hapticsim::bindings::BindGeometry(m);
  hapticsim::bindings::BindCollision(m);
  hapticsim::bindings::BindImpedance(m);
  hapticsim::bindings::BindDynamics(m);
  hapticsim::bindings::BindEnv(m);
  hapticsim::bindings::BindRobot(m);
  hapticsim::bindings::BindDci(m);
}
