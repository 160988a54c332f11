# Python bindings (pybind11): the package `twist` in build/python/twist/, the compiled _twist
# module beside the package's .py files (every python/twist/*.py is copied there), so that
#   PYTHONPATH=build/python python3 -c "import twist"
# works after the normal build. Off (with a message) under the sanitizers and when the
# interpreter, its headers, numpy or pybind11 are missing.
if(TWIST_SANITIZE OR TWIST_FUZZ)
  message(STATUS "twist: Python bindings off under the sanitizers (an uninstrumented interpreter cannot load an ASan module)")
  return()
endif()

# The interpreter: Python3_EXECUTABLE when given, else the first python3 on PATH that imports
# numpy (a pyenv or venv python3 first on PATH often has none; the tests need numpy). The
# package itself imports numpy only when it makes an array, so any 3.x of the same minor
# version imports it.
function(twist_python_has python modules result)
  execute_process(COMMAND ${python} -c "import ${modules}" RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_QUIET)
  if(_rc EQUAL 0)
    set(${result} TRUE PARENT_SCOPE)
  else()
    set(${result} FALSE PARENT_SCOPE)
  endif()
endfunction()
if(NOT Python3_EXECUTABLE)
  set(_path "$ENV{PATH}")
  string(REPLACE ":" ";" _path "${_path}")
  foreach(_dir ${_path})
    if(EXISTS "${_dir}/python3" AND NOT IS_DIRECTORY "${_dir}/python3")
      twist_python_has("${_dir}/python3" numpy _ok)
      if(_ok)
        set(Python3_EXECUTABLE "${_dir}/python3" CACHE FILEPATH "Python interpreter of the bindings and their tests")
        break()
      endif()
    endif()
  endforeach()
endif()
if(NOT Python3_EXECUTABLE)
  message(STATUS "twist: Python bindings off: no python3 on PATH imports numpy (python3-numpy), or set -DPython3_EXECUTABLE")
  return()
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(NOT Python3_FOUND)
  message(STATUS "twist: Python bindings off: ${Python3_EXECUTABLE} without its headers (python3-dev)")
  return()
endif()
twist_python_has(${Python3_EXECUTABLE} numpy _numpy)
if(NOT _numpy)
  message(STATUS "twist: Python bindings off: ${Python3_EXECUTABLE} cannot import numpy (python3-numpy)")
  return()
endif()
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "twist: Python bindings off: pybind11 not found (pybind11-dev)")
  return()
endif()
message(STATUS "twist: Python bindings for ${Python3_EXECUTABLE} (${Python3_VERSION}), pybind11 ${pybind11_VERSION}")

set(TWIST_PYTHON_DIR ${CMAKE_BINARY_DIR}/python)
set(_sources ${CMAKE_CURRENT_SOURCE_DIR}/src/module.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/convert.cpp)
set(_libs twist_pipeline)
set(_defs)
if(TARGET twist_gen)
  list(APPEND _sources ${CMAKE_CURRENT_SOURCE_DIR}/src/sim.cpp)
  list(APPEND _libs twist_gen)
  list(APPEND _defs TWIST_PY_SIM)
endif()
if(TARGET twist_eval)
  list(APPEND _sources ${CMAKE_CURRENT_SOURCE_DIR}/src/eval.cpp)
  list(APPEND _libs twist_eval)
  list(APPEND _defs TWIST_PY_EVAL)
endif()
# NO_EXTRAS: no LTO of the whole estimator at link time (minutes on 2 cores) and no strip.
pybind11_add_module(_twist MODULE NO_EXTRAS ${_sources})
target_link_libraries(_twist PRIVATE ${_libs})
target_compile_definitions(_twist PRIVATE ${_defs})
set_target_properties(_twist PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${TWIST_PYTHON_DIR}/twist)
twist_warnings(_twist)

# The package's pure-Python files, copied at configure time (CONFIGURE_DEPENDS: a new file
# re-runs the configuration; configure_file re-copies an edited one).
file(GLOB _py CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/twist/*.py)
foreach(_f ${_py})
  get_filename_component(_n ${_f} NAME)
  configure_file(${_f} ${TWIST_PYTHON_DIR}/twist/${_n} COPYONLY)
endforeach()

if(NOT TWIST_BUILD_TESTS)
  return()
endif()
set(_env "PYTHONPATH=${TWIST_PYTHON_DIR}" "TWIST_BIN_DIR=${CMAKE_BINARY_DIR}/bin" "TWIST_SOURCE_DIR=${CMAKE_SOURCE_DIR}")

# `import twist` without numpy: with the interpreter found here (numpy must stay unimported) and
# with python3 on PATH (skipped when its minor version differs from the one built for).
add_test(NAME python_import
         COMMAND ${Python3_EXECUTABLE} -c "import sys, twist; assert 'numpy' not in sys.modules, 'import twist imported numpy'; print(twist.__doc__.splitlines()[0])")
add_test(NAME python_import_path_python3
         COMMAND sh -c "v=$(python3 -c 'import sys; print(\"%d.%d\" % sys.version_info[:2])') || exit 77; \
[ \"$v\" = ${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR} ] || { echo \"python3 on PATH is $v, the module is for ${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}\"; exit 77; }; \
python3 -c 'import twist; print(twist.__file__)'")
set_tests_properties(python_import python_import_path_python3 PROPERTIES LABELS "python;unit" ENVIRONMENT "${_env}" SKIP_RETURN_CODE 77 TIMEOUT 60)

twist_python_has(${Python3_EXECUTABLE} pytest _pytest)
if(NOT _pytest)
  message(STATUS "twist: Python tests not registered: ${Python3_EXECUTABLE} cannot import pytest (python3-pytest)")
  return()
endif()

# The sequence the sim tests share: 0.4 s of the room, made once by twist-gen (ctest runs this
# first for any test that needs it, with -R too).
set(_room ${CMAKE_BINARY_DIR}/python/tests/room)
if(TARGET twist-gen)
  add_test(NAME python_room_sequence
           COMMAND sh -c "rm -rf ${_room} && $<TARGET_FILE:twist-gen> -q --scene room --profile flip --duration 0.4 --seed 3 --noise realistic --out ${_room}")
  set_tests_properties(python_room_sequence PROPERTIES LABELS "python;sim" FIXTURES_SETUP twist_py_room TIMEOUT 300)
endif()

# One ctest test per python/tests/test_*.py; its first lines say
#   # LABELS: python unit | python sim          (sim: it needs the room sequence, twist-gen)
#   # NEEDS: <targets>                           (not registered when one is not built)
file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
foreach(_t ${_tests})
  get_filename_component(_name ${_t} NAME_WE)
  file(STRINGS ${_t} _labels_line REGEX "^# LABELS:" LIMIT_COUNT 1)
  file(STRINGS ${_t} _needs_line REGEX "^# NEEDS:" LIMIT_COUNT 1)
  string(REGEX REPLACE "^# LABELS:[ ]*" "" _labels "${_labels_line}")
  string(REGEX REPLACE "^# NEEDS:[ ]*" "" _needs "${_needs_line}")
  separate_arguments(_labels)
  separate_arguments(_needs)
  set(_ok TRUE)
  foreach(_n ${_needs})
    if(NOT TARGET ${_n})
      set(_ok FALSE)
    endif()
  endforeach()
  if(NOT _ok)
    message(STATUS "twist: python ${_name} not registered (needs ${_needs})")
    continue()
  endif()
  string(REGEX REPLACE "^test_" "python_" _test ${_name})
  add_test(NAME ${_test}
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider --basetemp=${CMAKE_BINARY_DIR}/python/tests/tmp_${_name} ${_t})
  set_tests_properties(${_test} PROPERTIES LABELS "${_labels}" ENVIRONMENT "${_env};TWIST_ROOM_SEQUENCE=${_room}" TIMEOUT 300)
  if("sim" IN_LIST _labels)
    set_tests_properties(${_test} PROPERTIES FIXTURES_REQUIRED twist_py_room)
  endif()
endforeach()
