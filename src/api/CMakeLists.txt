# HTTP control API of the vehicle service (docs/api.md).
add_library(mecanum_api STATIC state_json.cpp api_server.cpp)
target_include_directories(mecanum_api PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(mecanum_api PUBLIC mecanum_service mecanum_io nlohmann_json::nlohmann_json
  PRIVATE fmt::fmt)
