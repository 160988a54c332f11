# Warnings for the project's own code only (third-party headers are SYSTEM).
function(twist_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wno-unused-parameter)
endfunction()

# twist_module(NAME <lib> DIR <folder> [DEPS ...] [EXCLUDE <file names>])
# A library made of every .cpp in <folder> but the excluded ones. New files join without
# touching CMake; a module whose folder has no sources yet is an INTERFACE library.
function(twist_module)
  cmake_parse_arguments(M "" "NAME;DIR" "DEPS;EXCLUDE" ${ARGN})
  file(GLOB _src CONFIGURE_DEPENDS ${M_DIR}/*.cpp)
  foreach(_x ${M_EXCLUDE})
    list(REMOVE_ITEM _src ${M_DIR}/${_x})
  endforeach()
  if(_src)
    add_library(${M_NAME} STATIC ${_src})
    target_link_libraries(${M_NAME} PUBLIC ${M_DEPS})
    twist_warnings(${M_NAME})
  else()
    add_library(${M_NAME} INTERFACE)
    target_link_libraries(${M_NAME} INTERFACE ${M_DEPS})
  endif()
endfunction()

# twist_tool(<name> <source> <libs...>): an executable in build/bin.
function(twist_tool name src)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE ${ARGN})
  twist_warnings(${name})
endfunction()
