cmake_minimum_required(VERSION 3.16)
project(ebts_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/AgentStep.msg"
  "msg/BehaviorTable.msg"
  "msg/EpisodeResult.msg"
  "msg/EvaluationRequest.msg"
  "msg/EvaluationResult.msg"
  "msg/Fitness.msg"
  "msg/GenerationStats.msg"
  "msg/Individual.msg"
  "msg/Genome.msg"
  "msg/RunInfo.msg"
  "msg/Tactile.msg"
  "msg/WorkerEvent.msg"
  "msg/WorkerStatus.msg"
  "msg/WorldEpisode.msg"
  "srv/SetRate.srv"
  "srv/Step.srv"
  DEPENDENCIES builtin_interfaces std_msgs
)

# The ROS 2 pip wheels were built in a manylinux image, and the Python targets
# they export name that image's include folders (/opt/python/...), which CMake
# rejects. Drop include folders that do not exist on this machine; the
# generator adds this interpreter's own. A no-op on a system ROS 2 install.
get_directory_property(_ebts_imported IMPORTED_TARGETS)
foreach(_target IN LISTS _ebts_imported)
  get_target_property(_includes ${_target} INTERFACE_INCLUDE_DIRECTORIES)
  if(_includes)
    set(_kept "")
    foreach(_dir IN LISTS _includes)
      if(EXISTS "${_dir}" OR _dir MATCHES "\\$<")
        list(APPEND _kept "${_dir}")
      endif()
    endforeach()
    set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_kept}")
  endif()
endforeach()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
