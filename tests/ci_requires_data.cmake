# Runs a test binary as CI does (CI=true) but with the real data missing (AAM25D_DATA naming a
# folder that does not exist): the run must fail and name the folder, not skip the tests that
# need it and pass (tests/test_data.cpp). Usage: cmake -DBINARY=... -DFILTER=... -P this file.
set(missing "/nonexistent/aam25d-data")
set(ENV{CI} true)
set(ENV{AAM25D_DATA} ${missing})
execute_process(COMMAND ${BINARY} --gtest_filter=${FILTER} RESULT_VARIABLE rc
                OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(rc EQUAL 0)
  message(FATAL_ERROR "CI=true with no data at ${missing}: ${BINARY} passed\n${out}")
endif()
string(FIND "${out}" "${missing}" at)
if(at LESS 0)
  message(FATAL_ERROR "CI=true with no data: the failure does not name ${missing}\n${out}")
endif()
message(STATUS "failed as it should (exit ${rc}), naming ${missing}")
