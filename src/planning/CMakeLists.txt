find_package(yaml-cpp REQUIRED)
add_library(mecanum_planning STATIC
  scene.cpp
  dynamic_obstacle.cpp
  cspace.cpp
  kdtree.cpp
  rrt.cpp
  rrt_connect.cpp
  rrt_star.cpp
  visibility.cpp
  smoothing.cpp
  clearance.cpp
  centring.cpp
  planner.cpp)
target_include_directories(mecanum_planning PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(mecanum_planning PUBLIC mecanum_core mecanum_trajectory PRIVATE yaml-cpp fmt::fmt)
