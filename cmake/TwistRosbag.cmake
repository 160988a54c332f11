# ROS 1 bag support (twist/io/rosbag.h): Debian's librosbag-storage-dev and the message headers
# of libsensor-msgs-dev, libgeometry-msgs-dev, libnav-msgs-dev, libtf2-msgs-dev, libstd-msgs-dev
# (roscpp serialization from libroscpp-core-dev, pulled in by them).
#
# Found by hand, not through the files the packages ship: rosbag_storage.pc requires a
# pluginlib.pc that Debian 12 does not install (pkg-config fails), and rosbag_storageConfig.cmake
# find_package()s pluginlib, whose config is ROS 2's ament: it runs Python scripts that need
# ament_package with whatever python3 comes first (it fails with pyenv's) and adds pluginlib,
# class_loader, ament_index and rcutils to the link line. twist calls none of them: rosbag
# itself loads its compression and encryption plugins.
#
# Sets TWIST_HAVE_ROSBAG and the INTERFACE target twist_ros1 (include folders and libraries).
set(TWIST_HAVE_ROSBAG OFF)
if(NOT TWIST_BUILD_ROSBAG)
  return()
endif()
find_path(TWIST_ROSBAG_INCLUDE_DIR rosbag/bag.h)
set(_twist_ros_headers ros/serialization.h std_msgs/String.h sensor_msgs/PointCloud2.h sensor_msgs/Imu.h
    sensor_msgs/CameraInfo.h geometry_msgs/PoseStamped.h geometry_msgs/TwistStamped.h nav_msgs/Odometry.h
    tf2_msgs/TFMessage.h)
set(_twist_ros_missing "")
foreach(_h ${_twist_ros_headers})
  string(MAKE_C_IDENTIFIER "TWIST_ROS_H_${_h}" _var)
  find_path(${_var} ${_h})
  if(NOT ${_var})
    list(APPEND _twist_ros_missing ${_h})
  endif()
endforeach()
# rosbag/bag.h includes pluginlib's class loader (for its encryption plugins), which includes
# class_loader, rcpputils, rcutils and ament_index_cpp headers, each in its own folder.
set(_twist_ros_dirs "")
foreach(_pair "pluginlib;pluginlib/class_loader.hpp" "class_loader;class_loader/class_loader.hpp"
              "rcpputils;rcpputils/filesystem_helper.hpp" "rcutils;rcutils/types.h"
              "ament_index_cpp;ament_index_cpp/get_package_prefix.hpp")
  list(GET _pair 0 _sub)
  list(GET _pair 1 _h)
  find_path(TWIST_ROS_INC_${_sub} ${_h} PATH_SUFFIXES ${_sub})
  if(TWIST_ROS_INC_${_sub})
    list(APPEND _twist_ros_dirs ${TWIST_ROS_INC_${_sub}})
  else()
    list(APPEND _twist_ros_missing ${_h})
  endif()
endforeach()
foreach(_l rosbag_storage roscpp_serialization rostime cpp_common console_bridge)
  find_library(TWIST_ROS_LIB_${_l} ${_l})
  if(NOT TWIST_ROS_LIB_${_l})
    list(APPEND _twist_ros_missing lib${_l})
  endif()
endforeach()
if(NOT TWIST_ROSBAG_INCLUDE_DIR)
  list(APPEND _twist_ros_missing rosbag/bag.h)
endif()
if(_twist_ros_missing)
  message(STATUS "twist: ROS bag support off (missing ${_twist_ros_missing}: apt-get install librosbag-storage-dev "
                 "libsensor-msgs-dev libgeometry-msgs-dev libnav-msgs-dev libtf2-msgs-dev libstd-msgs-dev)")
  return()
endif()
find_package(Boost REQUIRED)  # rosbag's headers use Boost's (header-only parts)
add_library(twist_ros1 INTERFACE)
target_include_directories(twist_ros1 SYSTEM INTERFACE ${TWIST_ROSBAG_INCLUDE_DIR} ${_twist_ros_dirs} ${Boost_INCLUDE_DIRS})
target_link_libraries(twist_ros1 INTERFACE ${TWIST_ROS_LIB_rosbag_storage} ${TWIST_ROS_LIB_roscpp_serialization}
                      ${TWIST_ROS_LIB_rostime} ${TWIST_ROS_LIB_cpp_common} ${TWIST_ROS_LIB_console_bridge})
set(TWIST_HAVE_ROSBAG ON)
message(STATUS "twist: ROS bag support on (${TWIST_ROS_LIB_rosbag_storage})")
