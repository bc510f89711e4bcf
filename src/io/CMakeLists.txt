add_library(mecanum_io STATIC pty.cpp http_server.cpp serial_port.cpp)
target_include_directories(mecanum_io PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(mecanum_io PUBLIC mecanum_core PRIVATE PkgConfig::HTTPLIB fmt::fmt)
