# The Python module `aam25d` (pybind11): built into build/python/, importable with
# PYTHONPATH=build/python; `cmake --install` puts it in <prefix>/lib/python3/dist-packages
# (Debian's path for packages of every python3 version; /usr/local prefixes:
# PYTHONPATH=<prefix>/lib/python3/dist-packages).
# NO_EXTRAS: no link-time optimisation (a slow serial link for no measurable gain: the fitting
# code is in the static libraries, compiled without it).
pybind11_add_module(aam25d_python NO_EXTRAS aam25d_module.cpp numpy_convert.cpp)
set_target_properties(aam25d_python PROPERTIES
  OUTPUT_NAME aam25d
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(aam25d_python PRIVATE aam25d_fitter aam25d_datasets)
target_compile_definitions(aam25d_python PRIVATE EIGEN_DONT_PARALLELIZE)
install(TARGETS aam25d_python LIBRARY DESTINATION lib/python3/dist-packages)
