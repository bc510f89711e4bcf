# VDA 5050 (2.1, 3.0) over MQTT: a front end of the vehicle service (docs/vda5050.md).
add_library(mecanum_vda5050 STATIC protocol.cpp order.cpp adapter.cpp)
target_include_directories(mecanum_vda5050 PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(mecanum_vda5050 PUBLIC mecanum_service mecanum_mqtt nlohmann_json::nlohmann_json
  PRIVATE fmt::fmt)
