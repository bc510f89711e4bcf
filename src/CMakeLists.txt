# One library per module; dependencies follow the data flow (docs/architecture.md).

add_library(mecanum_core INTERFACE)
target_include_directories(mecanum_core INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

# The firmware's portable core (C++14, no STL) is compiled into the host as
# well, in its own dialect, so host tests and the simulator run the real logic.
add_library(mecanum_fw_core STATIC
  ${PROJECT_SOURCE_DIR}/firmware/core/protocol.cpp
  ${PROJECT_SOURCE_DIR}/firmware/core/settings.cpp
  ${PROJECT_SOURCE_DIR}/firmware/core/sonar_protocol.cpp
  ${PROJECT_SOURCE_DIR}/firmware/core/sonar_bus.cpp
  ${PROJECT_SOURCE_DIR}/firmware/core/vehicle_core.cpp)
set_target_properties(mecanum_fw_core PROPERTIES CXX_STANDARD 14)
target_include_directories(mecanum_fw_core PUBLIC ${PROJECT_SOURCE_DIR}/firmware/core)

add_library(mecanum_kinematics STATIC kinematics/mecanum.cpp)
target_link_libraries(mecanum_kinematics PUBLIC mecanum_core mecanum_fw_core)

add_library(mecanum_control STATIC
  control/legacy_convention.cpp
  control/pose_controller.cpp
  control/docking.cpp
  control/count_odometry.cpp
  control/tracking_controller.cpp
  control/estimator.cpp
  control/plant_identification.cpp)
target_link_libraries(mecanum_control PUBLIC mecanum_kinematics mecanum_trajectory PRIVATE fmt::fmt)
# Start pose from several agreeing tracker samples.
target_sources(mecanum_control PRIVATE control/pose_acquisition.cpp)

add_subdirectory(trajectory)
add_subdirectory(planning)
add_subdirectory(report)
add_subdirectory(safety)
add_subdirectory(io)
add_subdirectory(sim)
add_subdirectory(service)
add_subdirectory(api)
add_subdirectory(vda5050)
