# One file per unit under test: tests/test_<unit>.cpp. Each file declares on its first lines
#   // LIBS: <the libraries it links>
#   // LABELS: unit | sim | e2e
# and joins the suite without touching this file. GoogleTest cases become ctest tests.
include(GoogleTest)

add_subdirectory(fuzz)
if(TWIST_FUZZ)
  return()  # a fuzzing build holds the fuzz targets only
endif()

file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(_t ${_tests})
  get_filename_component(_name ${_t} NAME_WE)
  file(STRINGS ${_t} _libs_line REGEX "^// LIBS:" LIMIT_COUNT 1)
  file(STRINGS ${_t} _labels_line REGEX "^// LABELS:" LIMIT_COUNT 1)
  string(REGEX REPLACE "^// LIBS:[ ]*" "" _libs "${_libs_line}")
  string(REGEX REPLACE "^// LABELS:[ ]*" "" _labels "${_labels_line}")
  separate_arguments(_libs)
  separate_arguments(_labels)
  if(NOT _labels)
    set(_labels unit)
  endif()
  set(_ok TRUE)
  foreach(_l ${_libs})
    if(NOT TARGET ${_l})
      set(_ok FALSE)
    endif()
  endforeach()
  if(NOT _ok)
    message(STATUS "twist: ${_name} not built (needs ${_libs})")
    continue()
  endif()
  add_executable(${_name} ${_t})
  set_target_properties(${_name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  target_link_libraries(${_name} PRIVATE ${_libs} GTest::gtest GTest::gtest_main GTest::gmock)
  target_include_directories(${_name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${_name} PRIVATE
    TWIST_SHARED_DATA_DIR="${TWIST_SHARED_DATA_DIR}"
    TWIST_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
    TWIST_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  twist_warnings(${_name})
  gtest_discover_tests(${_name}
    DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS "${_labels}" SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]"
               ENVIRONMENT "TWIST_SHARED_DATA_DIR=${TWIST_SHARED_DATA_DIR}")
endforeach()

# setup.sh is complete: every header, library and config the build used, and every shared
# library a short run of the tools loaded (Mesa's dlopen'd driver included), comes from a package
# setup.sh installs or pulls in. Catches what a fresh Debian 12 lacks though this machine has it.
set(_probe_dir ${CMAKE_BINARY_DIR}/tests/setup_probe)
if(TARGET twist-gen AND TARGET twist-eval)
  set(_probe bash -c "rm -rf ${_probe_dir} && \
$<TARGET_FILE:twist-gen> -q --scene room --profile spin --duration 0.05 --seed 1 --out ${_probe_dir}/seq && \
$<TARGET_FILE:twist-estimate> --seq ${_probe_dir}/seq --out ${_probe_dir}/est && \
$<TARGET_FILE:twist-eval> --seq ${_probe_dir}/seq --est ${_probe_dir}/est --plots ${_probe_dir}/plots")
else()
  set(_probe bash -c "$<TARGET_FILE:twist-estimate> --help")
endif()
add_test(NAME setup_complete
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_setup.sh ${CMAKE_SOURCE_DIR}/setup.sh ${CMAKE_BINARY_DIR} -- ${_probe})
set_tests_properties(setup_complete PROPERTIES LABELS unit SKIP_RETURN_CODE 77 TIMEOUT 300)

# Mutated inputs: twist-estimate and twist-eval on zzuf-mutated files exit 0 or 1, never on a
# signal (set TWIST_MUTATIONS for more than 20 copies of each file).
if(TARGET twist-gen AND TARGET twist-eval)
  add_test(NAME mutated_inputs
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_mutated_inputs.sh ${CMAKE_BINARY_DIR}/bin ${CMAKE_BINARY_DIR}/tests/mutated_inputs)
  set_tests_properties(mutated_inputs PROPERTIES LABELS e2e SKIP_RETURN_CODE 77 TIMEOUT 900)
endif()

# Atomic outputs: twist-gen and twist-estimate killed at random instants leave whole files or
# temporary (*.partial) ones, never a half file under a final name.
if(TARGET twist-gen)
  add_test(NAME kill_leaves_whole_files
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_kill.sh ${CMAKE_BINARY_DIR}/bin ${CMAKE_BINARY_DIR}/tests/kill_test)
  set_tests_properties(kill_leaves_whole_files PROPERTIES LABELS e2e TIMEOUT 600)
endif()

# twist-convert on the shared nuScenes scene, then twist-estimate and twist-eval on it, and the
# converter's refusals.
if(TARGET twist-convert AND TARGET twist-eval)
  add_test(NAME convert_nuscenes
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_convert.sh ${CMAKE_BINARY_DIR}/bin ${CMAKE_BINARY_DIR}/tests/convert_test ${TWIST_SHARED_DATA_DIR})
  set_tests_properties(convert_nuscenes PROPERTIES LABELS e2e SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()

# ROS 1 bags in twist-convert (built when rosbag_storage is): tests/rosbag/
if(TARGET twist_rosbag AND TARGET twist-convert)
  add_subdirectory(rosbag)
endif()
