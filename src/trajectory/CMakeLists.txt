add_library(mecanum_trajectory STATIC
  motion_profile.cpp
  profile1d.cpp
  path.cpp
  trajectory.cpp
  lead_in.cpp
  path_speed.cpp
  stop.cpp)
target_include_directories(mecanum_trajectory PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(mecanum_trajectory PUBLIC mecanum_core PRIVATE fmt::fmt)
