# liftoff_msgs: ROS 2 Jazzy interface package, built with ament_cmake + rosidl from the
# ros-* PyPI wheels (no system ROS). Driven by scikit-build-core (see pyproject.toml):
# the CMake install prefix is the wheel's data dir, i.e. the venv's sys.prefix, so the
# result has the same layout as the ros-* wheels (lib/, share/, lib/pythonX.Y/site-packages).
cmake_minimum_required(VERSION 3.22)
project(liftoff_msgs)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# The Python that runs the build (scikit-build-core passes Python3_EXECUTABLE).
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)

# Where the ros-* wheels live: a venv's sys.prefix (with --no-build-isolation) or pip's
# isolated build-env prefixes. ament's package lookup reads $ENV{AMENT_PREFIX_PATH} at
# configure time, find_package() needs CMAKE_PREFIX_PATH.
execute_process(
  COMMAND "${Python3_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/cmake/ros_prefixes.py"
  OUTPUT_VARIABLE _ros_prefixes
  OUTPUT_STRIP_TRAILING_WHITESPACE
  RESULT_VARIABLE _ros_prefixes_rc)
if(NOT _ros_prefixes_rc EQUAL 0 OR _ros_prefixes STREQUAL "")
  message(FATAL_ERROR "liftoff_msgs: no prefix with share/ament_index found for ${Python3_EXECUTABLE}; "
    "install requirements/runtime.txt and requirements/build.txt first")
endif()
string(REPLACE "\n" ";" _ros_prefixes "${_ros_prefixes}")
list(JOIN _ros_prefixes ":" _ament_prefix_path)
set(ENV{AMENT_PREFIX_PATH} "${_ament_prefix_path}")
list(PREPEND CMAKE_PREFIX_PATH ${_ros_prefixes})
message(STATUS "liftoff_msgs: ROS prefixes: ${_ros_prefixes}")

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/LiftoffMargin.msg"
  "msg/LiftoffWarning.msg"
  "msg/DriveTruth.msg"
  "msg/LiftoffCalibration.msg"
  DEPENDENCIES std_msgs
)

# The wheels' exported <pkg>__rosidl_generator_py targets carry the include directories of
# the machine they were built on (/opt/python/cp311-cp311/include/python3.11 and a numpy
# include under it). Re-point them at this Python's and numpy's headers.
get_property(_imported_targets DIRECTORY PROPERTY IMPORTED_TARGETS)
foreach(_target IN LISTS _imported_targets)
  get_target_property(_incs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
  if(NOT _incs)
    continue()
  endif()
  set(_new_incs "")
  set(_changed FALSE)
  foreach(_inc IN LISTS _incs)
    if(_inc MATCHES "^/opt/python/" AND NOT EXISTS "${_inc}")
      set(_changed TRUE)
    else()
      list(APPEND _new_incs "${_inc}")
    endif()
  endforeach()
  if(_changed)
    list(APPEND _new_incs ${Python3_INCLUDE_DIRS} ${Python3_NumPy_INCLUDE_DIRS})
    list(REMOVE_DUPLICATES _new_incs)
    set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_new_incs}")
    message(STATUS "liftoff_msgs: re-pointed include dirs of ${_target}")
  endif()
endforeach()

# ros2-run registration of the project's Python package liftoff_warning (pip-installed from
# the main pyproject.toml): ament index marker, package.xml and the executable that
# `ros2 run liftoff_warning liftoff_warning_node` starts. Installed from here because
# setuptools does not install [tool.setuptools.data-files] in editable installs (pip -e).
ament_index_register_resource("packages" PACKAGE_NAME liftoff_warning)
install(FILES ros2_run/package.xml DESTINATION share/liftoff_warning)
install(PROGRAMS ros2_run/liftoff_warning_node DESTINATION lib/liftoff_warning)

ament_export_dependencies(rosidl_default_runtime std_msgs)
ament_package()
