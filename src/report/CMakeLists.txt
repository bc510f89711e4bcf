add_library(mecanum_report STATIC plot.cpp scene_chart.cpp)
target_include_directories(mecanum_report PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(mecanum_report
  PUBLIC mecanum_core mecanum_planning mecanum_trajectory
  PRIVATE PkgConfig::CAIRO fmt::fmt nlohmann_json::nlohmann_json)
