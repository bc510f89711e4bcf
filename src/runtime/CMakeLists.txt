add_library(mecanum_runtime STATIC drive_loop.cpp vehicle_command.cpp lockstep_run.cpp)
target_include_directories(mecanum_runtime PUBLIC ${PROJECT_SOURCE_DIR}/src)
add_library(mecanum_realtime STATIC realtime_run.cpp)
target_link_libraries(mecanum_realtime PUBLIC mecanum_runtime mecanum_io PRIVATE mecanum_control fmt::fmt)

target_link_libraries(mecanum_runtime
  PUBLIC mecanum_control mecanum_trajectory mecanum_planning mecanum_report mecanum_sim
  PRIVATE mecanum_fw_core fmt::fmt)
