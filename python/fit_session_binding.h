#pragma once
// aam25d.FitSession: aam25d-fit's runs inside Python (aam25d-batch's workers).
#include <pybind11/pybind11.h>

namespace aam25d::python {

void bindFitSession(pybind11::module_& m);

}  // namespace aam25d::python
