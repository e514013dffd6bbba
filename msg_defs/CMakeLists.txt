cmake_minimum_required(VERSION 3.8)
project(spacebot_msgs)

# Interface package for spacebot_ros (spec section 6): internal states with no standard type.
# Builds with colcon on a full ROS 2 Jazzy install, and with plain CMake against the
# pip-installed ros-jazzy-* wheels (scripts/build_interfaces.sh).

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

set(msg_files
  "msg/IdentifierState.msg"
  "msg/ControllerTerms.msg"
  "msg/PsoState.msg"
  "msg/Momentum.msg"
  "msg/PayloadEstimate.msg"
  "msg/RecordBatch.msg"
)

rosidl_generate_interfaces(${PROJECT_NAME}
  ${msg_files}
  DEPENDENCIES std_msgs
)

ament_export_dependencies(rosidl_default_runtime)

ament_package()
