# Safety: the sonars' obstacle layer, protective and warning fields, detected
# obstacles for the planner. Pure value types, no I/O, no clock.
add_library(mecanum_safety STATIC
  sonar.cpp
  pose_history.cpp
  obstacle_layer.cpp
  obstacle_tracks.cpp
  safety_field.cpp
  detected_obstacles.cpp
  heading_sweep.cpp)
target_include_directories(mecanum_safety PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(mecanum_safety PUBLIC mecanum_core mecanum_kinematics mecanum_planning mecanum_trajectory
                                     PRIVATE fmt::fmt)
