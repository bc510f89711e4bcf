add_library(mecanum_io STATIC pty.cpp http_server.cpp serial_port.cpp tracker_client.cpp tracker_answer.cpp
  http_connection.cpp worker_pool.cpp event_stream.cpp)
target_include_directories(mecanum_io PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(mecanum_io PUBLIC mecanum_core PUBLIC nlohmann_json::nlohmann_json PRIVATE PkgConfig::HTTPLIB fmt::fmt)

# The vehicle's protocol client: pure (no descriptors, no clock), so tests drive it against the
# firmware core itself; mecanum_io users get it too.
add_library(mecanum_vehicle_link STATIC vehicle_reply.cpp vehicle_link.cpp)
target_include_directories(mecanum_vehicle_link PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(mecanum_vehicle_link PUBLIC mecanum_core mecanum_fw_core mecanum_control PRIVATE fmt::fmt)
target_link_libraries(mecanum_io PUBLIC mecanum_vehicle_link)

# MQTT (the VDA 5050 front end): libmosquitto, Debian's libmosquitto-dev (docs/dependencies.md).
# Its own library so that only the fleet interface links it.
pkg_check_modules(MOSQUITTO REQUIRED IMPORTED_TARGET libmosquitto)
add_library(mecanum_mqtt STATIC mqtt_client.cpp)
target_include_directories(mecanum_mqtt PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(mecanum_mqtt PUBLIC mecanum_core PRIVATE PkgConfig::MOSQUITTO fmt::fmt)
