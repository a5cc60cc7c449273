cmake_minimum_required(VERSION 3.16)
project(sa_qd_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(Python3 REQUIRED COMPONENTS Interpreter Development NumPy)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Obstacle.msg"
  "msg/Scenario.msg"
  "msg/Goal.msg"
  "msg/Scene.msg"
  "msg/Belief.msg"
  "msg/Measures.msg"
  "msg/EvaluationResult.msg"
  "msg/EpisodeStart.msg"
  "msg/EpisodeAck.msg"
  "msg/SteppingRecord.msg"
  "srv/EvaluateScenario.srv"
  DEPENDENCIES std_msgs geometry_msgs
)

# The ros-jazzy wheels export *__rosidl_generator_py targets whose include directories
# point at the wheel builder's interpreter (/opt/python/...). Point them at this one.
get_property(_imported DIRECTORY PROPERTY IMPORTED_TARGETS)
foreach(_t ${_imported})
  get_target_property(_inc ${_t} INTERFACE_INCLUDE_DIRECTORIES)
  if(_inc AND "${_inc}" MATCHES "/opt/python/")
    set(_fixed "")
    foreach(_d ${_inc})
      if("${_d}" MATCHES "/opt/python/")
        if("${_d}" MATCHES "numpy")
          list(APPEND _fixed "${Python3_NumPy_INCLUDE_DIRS}")
        else()
          list(APPEND _fixed "${Python3_INCLUDE_DIRS}")
        endif()
      else()
        list(APPEND _fixed "${_d}")
      endif()
    endforeach()
    list(REMOVE_DUPLICATES _fixed)
    set_target_properties(${_t} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_fixed}")
  endif()
endforeach()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
