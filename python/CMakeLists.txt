# The Python module `aam25d` (pybind11): built into build/python/, importable with
# PYTHONPATH=build/python; `cmake --install` puts it in <prefix>/lib/python3/dist-packages
# (Debian's path for packages of every python3 version; /usr/local prefixes:
# PYTHONPATH=<prefix>/lib/python3/dist-packages).
# NO_EXTRAS: no link-time optimisation (a slow serial link for no measurable gain: the fitting
# code is in the static libraries, compiled without it).
pybind11_add_module(aam25d_python NO_EXTRAS aam25d_module.cpp fit_session_binding.cpp
  numpy_convert.cpp)
set_target_properties(aam25d_python PROPERTIES
  OUTPUT_NAME aam25d
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
# aam25d_fit_tool: FitSession, aam25d-fit's outputs written by its own code.
target_link_libraries(aam25d_python PRIVATE aam25d_fit_tool aam25d_fitter aam25d_datasets)
target_compile_definitions(aam25d_python PRIVATE EIGEN_DONT_PARALLELIZE)
install(TARGETS aam25d_python LIBRARY DESTINATION lib/python3/dist-packages)

# aam25d-batch (aam25d_dask.py, over the module): build/bin/aam25d-batch imports the module from
# build/python, the installed one from the install's dist-packages. Copied at build time, so an
# edit of aam25d_dask.py needs no reconfiguration.
add_custom_command(OUTPUT ${PROJECT_BINARY_DIR}/python/aam25d_dask.py
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/aam25d_dask.py
          ${PROJECT_BINARY_DIR}/python/aam25d_dask.py
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/aam25d_dask.py)
set(AAM25D_BATCH_MODULE_DIR ${PROJECT_BINARY_DIR}/python)
configure_file(aam25d-batch.in ${PROJECT_BINARY_DIR}/bin/aam25d-batch
  FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ
                   WORLD_EXECUTE @ONLY)
set(AAM25D_BATCH_MODULE_DIR ${CMAKE_INSTALL_PREFIX}/lib/python3/dist-packages)
configure_file(aam25d-batch.in ${CMAKE_CURRENT_BINARY_DIR}/install/aam25d-batch @ONLY)
add_custom_target(aam25d_batch ALL DEPENDS ${PROJECT_BINARY_DIR}/python/aam25d_dask.py)
install(FILES aam25d_dask.py DESTINATION lib/python3/dist-packages)
install(PROGRAMS ${CMAKE_CURRENT_BINARY_DIR}/install/aam25d-batch DESTINATION bin)
