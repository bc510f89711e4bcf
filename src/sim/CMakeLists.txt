add_library(mecanum_sim STATIC
  vehicle_model.cpp
  tracker_model.cpp
  link_model.cpp
  lockstep_world.cpp)
target_include_directories(mecanum_sim PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(mecanum_sim PUBLIC mecanum_fw_core mecanum_kinematics mecanum_control mecanum_planning PRIVATE fmt::fmt)
