# A downstream program built against an installed aam25d (cmake --install), as a tracker would:
#   cmake -S tests/install_consumer -B build-consumer -DCMAKE_PREFIX_PATH=<prefix>
# tests/integration/install_test.cpp configures, builds and runs it.
cmake_minimum_required(VERSION 3.18)
project(aam25d_install_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(aam25d 0.1 REQUIRED)

add_executable(aam25d-consumer main.cpp)
target_link_libraries(aam25d-consumer PRIVATE aam25d::fitter)
