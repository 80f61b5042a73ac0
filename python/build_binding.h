#pragma once
// aam25d.build: aam25d-build's runs inside Python, and the pieces a cluster's workers run for it
// (aam25d-build-dask, python/aam25d_dask_build.py).
#include <pybind11/pybind11.h>

namespace aam25d::python {

void bindBuild(pybind11::module_& m);

}  // namespace aam25d::python
