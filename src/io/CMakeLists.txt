add_library(mecanum_io STATIC pty.cpp http_server.cpp serial_port.cpp tracker_client.cpp
  http_connection.cpp worker_pool.cpp event_stream.cpp)
target_include_directories(mecanum_io PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(mecanum_io PUBLIC mecanum_core PUBLIC nlohmann_json::nlohmann_json PRIVATE PkgConfig::HTTPLIB fmt::fmt)
