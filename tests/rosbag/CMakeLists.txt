# ROS 1 bags in twist-convert (twist/io/rosbag.h), checked with ROS's own Python: Debian's
# python3-rosbag, genmsg and genpy, run by the first python3 on PATH that imports them (pyenv's
# or a venv's may not; Debian's /usr/bin/python3 does when the packages of setup.sh are there).
function(twist_python_has_rosbag result candidate)
  execute_process(COMMAND ${candidate} -c "import rosbag, genmsg, genpy, numpy, h5py, yaml, sensor_msgs.msg, nav_msgs.msg, tf2_msgs.msg"
                  RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_QUIET)
  if(NOT _rc EQUAL 0)
    set(${result} FALSE PARENT_SCOPE)
  endif()
endfunction()
find_program(TWIST_ROSBAG_PYTHON NAMES python3 NAMES_PER_DIR VALIDATOR twist_python_has_rosbag
             DOC "python3 that imports rosbag, genmsg, genpy, numpy, h5py (the bag tests)")
if(NOT TWIST_ROSBAG_PYTHON)
  message(STATUS "twist: bag tests off (no python3 imports rosbag, genmsg, genpy, numpy, h5py: apt-get install python3-rosbag python3-h5py)")
  return()
endif()
message(STATUS "twist: bag tests with ${TWIST_ROSBAG_PYTHON}")

add_executable(rosbag_msgdefs ${CMAKE_CURRENT_SOURCE_DIR}/rosbag_msgdefs.cpp)
target_include_directories(rosbag_msgdefs PRIVATE ${CMAKE_SOURCE_DIR}/estimator/io/rosbag)
target_link_libraries(rosbag_msgdefs PRIVATE twist_ros1)
set_target_properties(rosbag_msgdefs PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
twist_warnings(rosbag_msgdefs)

set(_py ${TWIST_ROSBAG_PYTHON} -B)
set(_env "PYTHONPATH=${CMAKE_CURRENT_SOURCE_DIR}")
# The MD5 sums and definitions of dvs_msgs and prophesee_event_msgs are genmsg's.
add_test(NAME rosbag_msgdefs COMMAND ${_py} ${CMAKE_CURRENT_SOURCE_DIR}/msgdefs.py $<TARGET_FILE:rosbag_msgdefs>)
# A bag in another tool's conventions, written by python3-rosbag, read with a --topics map.
add_test(NAME rosbag_foreign COMMAND ${_py} ${CMAKE_CURRENT_SOURCE_DIR}/foreign_bag.py
         $<TARGET_FILE:twist-convert> ${CMAKE_BINARY_DIR}/tests/rosbag_foreign)
# Bad bags: a missing topic, an unknown Doppler field, a truncated file: exit 1, named.
# Under the sanitizers the damaged bags that make rosbag_storage itself overflow are left out
# (ASan reports Debian's library, not twist).
set(_sanitized "")
if(TWIST_SANITIZE)
  set(_sanitized sanitized)
endif()
add_test(NAME rosbag_bad COMMAND ${_py} ${CMAKE_CURRENT_SOURCE_DIR}/bad_bags.py
         $<TARGET_FILE:twist-convert> ${CMAKE_BINARY_DIR}/tests/rosbag_bad ${_sanitized})
set_tests_properties(rosbag_msgdefs rosbag_foreign rosbag_bad PROPERTIES LABELS "unit;bag" ENVIRONMENT "${_env}" TIMEOUT 120)

# A simulated room sequence -> bag (checked by python3-rosbag: types, every event and detection)
# -> sequence -> twist-estimate: byte-identical outputs.
if(TARGET twist-gen)
  add_test(NAME rosbag_roundtrip COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/roundtrip.sh ${CMAKE_BINARY_DIR}/bin
           ${CMAKE_BINARY_DIR}/tests/rosbag_roundtrip ${TWIST_ROSBAG_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(rosbag_roundtrip PROPERTIES LABELS "bag;sim;e2e" TIMEOUT 300)
endif()
