# The Python module `aam25d` (pybind11): built into build/python/, importable with
# PYTHONPATH=build/python; `cmake --install` puts it in <prefix>/lib/python3/dist-packages
# (Debian's path for packages of every python3 version; /usr/local prefixes:
# PYTHONPATH=<prefix>/lib/python3/dist-packages).
# NO_EXTRAS: no link-time optimisation (a slow serial link for no measurable gain: the fitting
# code is in the static libraries, compiled without it).
pybind11_add_module(aam25d_python NO_EXTRAS aam25d_module.cpp fit_session_binding.cpp
  build_binding.cpp numpy_convert.cpp)
set_target_properties(aam25d_python PROPERTIES
  OUTPUT_NAME aam25d
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
# aam25d_fit_tool: FitSession, aam25d-fit's outputs written by its own code; aam25d_build_tool:
# aam25d.build, aam25d-build's run.
target_link_libraries(aam25d_python PRIVATE aam25d_fit_tool aam25d_build_tool aam25d_fitter
  aam25d_datasets)
target_compile_definitions(aam25d_python PRIVATE EIGEN_DONT_PARALLELIZE)
install(TARGETS aam25d_python LIBRARY DESTINATION lib/python3/dist-packages)

# aam25d-batch (aam25d_dask.py) and aam25d-build-dask (aam25d_dask_build.py), over the module:
# build/bin/<program> imports the modules from build/python, the installed one from the
# install's dist-packages. Copied at build time, so an edit of a .py needs no reconfiguration.
set(copied)
foreach(pair "aam25d-batch:aam25d_dask" "aam25d-build-dask:aam25d_dask_build")
  string(REPLACE ":" ";" pair "${pair}")
  list(GET pair 0 program)
  list(GET pair 1 module)
  add_custom_command(OUTPUT ${PROJECT_BINARY_DIR}/python/${module}.py
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/${module}.py
            ${PROJECT_BINARY_DIR}/python/${module}.py
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}.py)
  list(APPEND copied ${PROJECT_BINARY_DIR}/python/${module}.py)
  set(AAM25D_BATCH_MODULE_DIR ${PROJECT_BINARY_DIR}/python)
  configure_file(${program}.in ${PROJECT_BINARY_DIR}/bin/${program}
    FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ
                     WORLD_EXECUTE @ONLY)
  set(AAM25D_BATCH_MODULE_DIR ${CMAKE_INSTALL_PREFIX}/lib/python3/dist-packages)
  configure_file(${program}.in ${CMAKE_CURRENT_BINARY_DIR}/install/${program} @ONLY)
  install(FILES ${module}.py DESTINATION lib/python3/dist-packages)
  install(PROGRAMS ${CMAKE_CURRENT_BINARY_DIR}/install/${program} DESTINATION bin)
endforeach()
add_custom_target(aam25d_batch ALL DEPENDS ${copied})
