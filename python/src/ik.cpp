#include "bindings.hpp"

namespace endo::python {

void bindIk(py::module_&) {}

}  // namespace endo::python
