# Fuzz targets of the readers: tests/fuzz/fuzz_<reader>.cpp, each an LLVMFuzzerTestOneInput.
#  - With TWIST_FUZZ=ON (clang): libFuzzer binaries under ASan + UBSan; the test fuzz.<reader>
#    fuzzes for TWIST_FUZZ_SECONDS from corpus/<reader> (new inputs go to the build folder,
#    crashers to fuzz_artifacts/). The sanitizers' defaults: cmake/sanitizer_options.c.
#  - Otherwise (GCC, the default build): each target linked with replay_main.cpp; the test
#    fuzz_replay.<reader> runs it on corpus/<reader> and crashers/<reader> (a crasher found once
#    stays a regression test: copy it to crashers/<reader>/).
# Both carry the label fuzz: `ctest -L fuzz`.
set(TWIST_FUZZ_SECONDS 60 CACHE STRING "seconds of fuzzing per target (TWIST_FUZZ=ON)")

# events.h5 seeds are binary and large (HDF5 chunks): written at build time, not kept in git.
add_executable(make_events_h5_seed ${CMAKE_CURRENT_SOURCE_DIR}/make_events_h5_seed.cpp)
target_link_libraries(make_events_h5_seed PRIVATE twist_io)
target_include_directories(make_events_h5_seed PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)  # tests/h5_builder.h
set(_h5_seeds ${CMAKE_BINARY_DIR}/fuzz_seeds/events_h5)
add_custom_command(OUTPUT ${_h5_seeds}/seed_20.h5 COMMAND make_events_h5_seed ${_h5_seeds} DEPENDS make_events_h5_seed)
add_custom_target(fuzz_seeds ALL DEPENDS ${_h5_seeds}/seed_20.h5)
file(GLOB _fuzz CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(_src ${_fuzz})
  get_filename_component(_exe ${_src} NAME_WE)
  string(REGEX REPLACE "^fuzz_" "" _reader ${_exe})
  set(_corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${_reader})
  set(_crashers ${CMAKE_CURRENT_SOURCE_DIR}/crashers/${_reader})
  if(_reader STREQUAL "events_h5")
    set(_corpus ${_h5_seeds})
  endif()
  set(_inputs ${_corpus})
  if(EXISTS ${_crashers})
    list(APPEND _inputs ${_crashers})  # libFuzzer stops on a corpus folder that does not exist
  endif()
  if(TWIST_FUZZ)
    add_executable(${_exe} ${_src})
    target_link_options(${_exe} PRIVATE -fsanitize=fuzzer)
    set(_work ${CMAKE_BINARY_DIR}/fuzz_corpus/${_reader})
    file(MAKE_DIRECTORY ${_work} ${CMAKE_BINARY_DIR}/fuzz_artifacts)
    add_test(NAME fuzz.${_reader}
             COMMAND ${_exe} -max_total_time=${TWIST_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048
                     -artifact_prefix=${CMAKE_BINARY_DIR}/fuzz_artifacts/${_reader}- ${_work} ${_inputs})
    set_tests_properties(fuzz.${_reader} PROPERTIES LABELS fuzz TIMEOUT 0)
  else()
    add_executable(${_exe} ${_src} ${CMAKE_CURRENT_SOURCE_DIR}/replay_main.cpp)
    add_test(NAME fuzz_replay.${_reader} COMMAND ${_exe} ${_inputs})
    set_tests_properties(fuzz_replay.${_reader} PROPERTIES LABELS "fuzz;unit")
  endif()
  target_link_libraries(${_exe} PRIVATE twist_pipeline)
  set_target_properties(${_exe} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  twist_warnings(${_exe})
endforeach()
