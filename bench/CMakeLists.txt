# Metrics, twist-eval, twist-bench and the micro-benchmarks.
add_library(twist_eval_headers INTERFACE)
target_include_directories(twist_eval_headers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
twist_module(NAME twist_eval DIR ${CMAKE_CURRENT_SOURCE_DIR}/src DEPS twist_eval_headers twist_io)
# The plots: twist-plot (matplotlib), its path baked into twist_eval (TWIST_PLOT overrides it).
include(${CMAKE_SOURCE_DIR}/python/plots.cmake)
set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/src/plot.cpp APPEND PROPERTY COMPILE_DEFINITIONS TWIST_PLOT_SCRIPT="${TWIST_PLOT_SCRIPT}")
if(TARGET twist-plot)
  add_dependencies(twist_eval twist-plot)
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/apps/twist_eval.cpp)
  twist_tool(twist-eval ${CMAKE_CURRENT_SOURCE_DIR}/apps/twist_eval.cpp twist_eval CLI11::CLI11)
endif()

# Micro-benchmarks: bench/micro/bench_<unit>.cpp -> build/bin/bench_<unit>.
# Each file names the libraries it needs on its first line: // LIBS: twist_radar ...
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/micro/bench_*.cpp)
foreach(_b ${_benches})
  get_filename_component(_name ${_b} NAME_WE)
  file(STRINGS ${_b} _libs_line REGEX "^// LIBS:" LIMIT_COUNT 1)
  string(REGEX REPLACE "^// LIBS:[ ]*" "" _libs "${_libs_line}")
  separate_arguments(_libs)
  twist_tool(${_name} ${_b} ${_libs} benchmark::benchmark)
  target_include_directories(${_name} PRIVATE ${CMAKE_SOURCE_DIR}/tests)  # tests/fixtures.h
endforeach()

if(TWIST_BUILD_SIM AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/apps/twist_bench.cpp)
  twist_tool(twist-bench ${CMAKE_CURRENT_SOURCE_DIR}/apps/twist_bench.cpp twist_eval twist_pipeline twist_gen CLI11::CLI11)
endif()
