#include "bindings.hpp"

namespace endo::python {

void bindCalibration(py::module_&) {}

}  // namespace endo::python
