# The estimator: no MuJoCo, no EGL. It must build on a robot with neither.
# One library per part, so that a user links only what they run.
add_library(twist_core_headers INTERFACE)
target_include_directories(twist_core_headers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(twist_core_headers INTERFACE Eigen3::Eigen)

# core: vocabulary types, geometry, camera models
twist_module(NAME twist_core     DIR ${CMAKE_CURRENT_SOURCE_DIR}/core     DEPS twist_core_headers)
# options: the one YAML options toolkit of every part (io/options.cpp; no HDF5)
add_library(twist_options STATIC ${CMAKE_CURRENT_SOURCE_DIR}/io/options.cpp)
target_link_libraries(twist_options PUBLIC twist_core_headers yaml-cpp)
twist_warnings(twist_options)
# io: sequence and estimate files (DESIGN section 4)
twist_module(NAME twist_io       DIR ${CMAKE_CURRENT_SOURCE_DIR}/io       DEPS twist_core twist_options yaml-cpp HDF5::HDF5
             EXCLUDE options.cpp)
# radar front-end: ego-velocity from Doppler scans (DESIGN 2.1)
twist_module(NAME twist_radar    DIR ${CMAKE_CURRENT_SOURCE_DIR}/radar    DEPS twist_core twist_options)
# Its row passes read no errno: without it GCC and Clang vectorise their square roots.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/radar/radar_scan.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
endif()
# event front-end: SAE, normal flow, angular velocity (DESIGN 2.2); its solves may run on a thread
find_package(Threads REQUIRED)
twist_module(NAME twist_events   DIR ${CMAKE_CURRENT_SOURCE_DIR}/events   DEPS twist_core twist_options Threads::Threads)
# back-end: B-splines and the fixed-lag smoother (DESIGN 2.3)
twist_module(NAME twist_backend  DIR ${CMAKE_CURRENT_SOURCE_DIR}/backend  DEPS twist_core Ceres::ceres twist_options)
# pipeline: front-ends and smoother over a sequence
twist_module(NAME twist_pipeline DIR ${CMAKE_CURRENT_SOURCE_DIR}/pipeline
             DEPS twist_io twist_radar twist_events twist_backend yaml-cpp)

add_library(twist::estimator ALIAS twist_pipeline)

# rosbag: ROS 1 bags <-> sequences (io/rosbag/, twist/io/rosbag.h), when rosbag_storage is found
include(TwistRosbag)
if(TWIST_HAVE_ROSBAG)
  twist_module(NAME twist_rosbag DIR ${CMAKE_CURRENT_SOURCE_DIR}/io/rosbag DEPS twist_io)
  target_link_libraries(twist_rosbag PRIVATE twist_ros1)
  target_compile_definitions(twist_rosbag PUBLIC TWIST_HAVE_ROSBAG=1)
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/apps/twist_estimate.cpp)
  twist_tool(twist-estimate ${CMAKE_CURRENT_SOURCE_DIR}/apps/twist_estimate.cpp twist_pipeline CLI11::CLI11)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/apps/twist_convert.cpp)
  twist_tool(twist-convert ${CMAKE_CURRENT_SOURCE_DIR}/apps/twist_convert.cpp twist_io CLI11::CLI11)
  if(TWIST_HAVE_ROSBAG)
    target_link_libraries(twist-convert PRIVATE twist_rosbag)
  endif()
endif()
