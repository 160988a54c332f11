cmake_minimum_required(VERSION 3.20)
project(twist VERSION 0.1.0 LANGUAGES C CXX)

# Release by default: the estimator and the simulator are only meaningful fast.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(TWIST_BUILD_SIM "Build the MuJoCo simulator and generators" ON)
option(TWIST_BUILD_TESTS "Build the tests" ON)
option(TWIST_BUILD_BENCH "Build the benchmarks and evaluation tools" ON)
option(TWIST_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer (any error aborts)" OFF)
option(TWIST_FUZZ "Build the readers' libFuzzer targets only (clang; implies the sanitizers)" OFF)
option(TWIST_BUILD_ROSBAG "ROS 1 bags in twist-convert, when Debian's librosbag-storage-dev is there" ON)
option(TWIST_BUILD_PYTHON "Build the Python bindings (pybind11) into build/python (off under TWIST_SANITIZE)" ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(TwistHelpers)

# Sanitizers for every target of the project (not for the system's libraries). UBSan does not
# recover: a report fails the test that made it.
if(TWIST_SANITIZE OR TWIST_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
  # Eigen switches to its own aligned allocator under ASan (Memory.h: !__SANITIZE_ADDRESS__),
  # while the uninstrumented libceres keeps malloc: a matrix Ceres allocates and we free would
  # be freed by the wrong allocator. glibc's (and ASan's) malloc is 16-byte aligned, which is
  # all Eigen asks for here, so keep Eigen on malloc as in the normal build.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_library(twist_sanitizer_options OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/cmake/sanitizer_options.c)
  target_compile_definitions(twist_sanitizer_options PRIVATE
    TWIST_LSAN_SUPPRESSIONS="${CMAKE_CURRENT_SOURCE_DIR}/tests/lsan.supp")
  link_libraries(twist_sanitizer_options)  # every target made below
endif()
if(TWIST_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "TWIST_FUZZ needs clang (libFuzzer): cmake -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
  add_compile_definitions(TWIST_FUZZING)  # libhdf5's crashes reach libFuzzer (io/events.cpp)
  set(TWIST_BUILD_SIM OFF)
  set(TWIST_BUILD_BENCH OFF)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(CLI11 CONFIG REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

# Where the tools find the MJCF scenes unless told otherwise (--scene-dir).
set(TWIST_SCENE_DIR "${CMAKE_CURRENT_SOURCE_DIR}/scenes")
# Where tests look for the real data slices (skipped when absent).
set(TWIST_SHARED_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder with the real recordings used by tests")

add_subdirectory(estimator)
if(TWIST_BUILD_SIM)
  find_package(mujoco REQUIRED)
  find_package(OpenGL REQUIRED COMPONENTS EGL OpenGL)
  add_subdirectory(sim)
  add_subdirectory(generators)
endif()
if(TWIST_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(TWIST_BUILD_TESTS OR TWIST_FUZZ)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
# After the tests: its tests join the suite. Switches itself off, saying why, when Python,
# numpy or pybind11 are missing.
if(TWIST_BUILD_PYTHON)
  add_subdirectory(python)
endif()
