# twist-plot: the matplotlib plots (python/twist/plots.py), included by bench/CMakeLists.txt.
#  - TWIST_PLOT_PYTHON: the interpreter that runs it, the first of these that imports matplotlib
#    and numpy: the one given (-DTWIST_PLOT_PYTHON=...), Python3_EXECUTABLE when the build found
#    one, python3 on PATH, Debian's python3 in /usr/bin (where PATH has another, e.g. pyenv's).
#  - build/bin/twist-plot: python/twist/plots.py under that interpreter's shebang, remade when
#    plots.py changes (python/CMakeLists.txt copies the module itself into build/python/twist/
#    with the bindings; twist-plot imports nothing of them).
#  - TWIST_PLOT_SCRIPT: build/bin/twist-plot, or empty when no interpreter fits (the bench tools
#    then warn that they write no plots); the tools take TWIST_PLOT from the environment over it.
# Run as a script (cmake -P) it writes twist-plot: -DSRC=plots.py -DDST=twist-plot -DPYTHON=...

if(CMAKE_SCRIPT_MODE_FILE)
  file(READ ${SRC} _text)
  string(REGEX REPLACE "^#![^\n]*\n" "" _text "${_text}")
  file(WRITE ${DST}.partial "#!${PYTHON}\n${_text}")
  file(CHMOD ${DST}.partial PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
  file(RENAME ${DST}.partial ${DST})
  return()
endif()

set(_candidates ${TWIST_PLOT_PYTHON} ${Python3_EXECUTABLE})
find_program(_twist_py_path NAMES python3 NO_CACHE)
find_program(_twist_py_debian NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH NO_CACHE)
list(APPEND _candidates ${_twist_py_path} ${_twist_py_debian})
set(_twist_plot_python "")
foreach(_py ${_candidates})
  execute_process(COMMAND ${_py} -c "import matplotlib, numpy" RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_QUIET)
  if(_rc EQUAL 0)
    set(_twist_plot_python ${_py})
    break()
  endif()
endforeach()
set(TWIST_PLOT_PYTHON "${_twist_plot_python}" CACHE FILEPATH "python3 that imports matplotlib and numpy (twist-plot)" FORCE)

set(TWIST_PLOT_SCRIPT "")
if(TWIST_PLOT_PYTHON)
  set(_src ${CMAKE_SOURCE_DIR}/python/twist/plots.py)
  set(TWIST_PLOT_SCRIPT ${CMAKE_BINARY_DIR}/bin/twist-plot)
  add_custom_command(OUTPUT ${TWIST_PLOT_SCRIPT}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/bin
    COMMAND ${CMAKE_COMMAND} -DSRC=${_src} -DDST=${TWIST_PLOT_SCRIPT} -DPYTHON=${TWIST_PLOT_PYTHON}
            -P ${CMAKE_SOURCE_DIR}/python/plots.cmake
    DEPENDS ${_src} ${CMAKE_SOURCE_DIR}/python/plots.cmake
    COMMENT "twist-plot (matplotlib, ${TWIST_PLOT_PYTHON})")
  add_custom_target(twist-plot ALL DEPENDS ${TWIST_PLOT_SCRIPT})
  message(STATUS "twist: plots with matplotlib through ${TWIST_PLOT_PYTHON}")
  if(TWIST_BUILD_TESTS)
    enable_testing()  # bench/ comes before the top level's enable_testing()
    add_test(NAME twist_plot
             COMMAND ${TWIST_PLOT_PYTHON} ${CMAKE_SOURCE_DIR}/tests/test_twist_plot.py ${TWIST_PLOT_SCRIPT}
                     ${CMAKE_BINARY_DIR}/tests/twist_plot)
    set_tests_properties(twist_plot PROPERTIES LABELS "unit;python" TIMEOUT 120)
  endif()
else()
  message(WARNING "twist: no python3 that imports matplotlib and numpy (apt-get install python3-matplotlib "
                  "python3-numpy, or -DTWIST_PLOT_PYTHON=...): twist-eval --plots and twist-bench write no plots")
endif()
