# HTTP control API of the vehicle service (docs/api.md).
add_library(mecanum_api STATIC state_json.cpp api_server.cpp)
target_include_directories(mecanum_api PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(mecanum_api PUBLIC mecanum_service mecanum_io nlohmann_json::nlohmann_json
  PRIVATE fmt::fmt)

# The operator console (web/, docs/console.md) compiled into the program: served at /.
file(GLOB MECANUM_CONSOLE_FILES CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/web/*.html ${PROJECT_SOURCE_DIR}/web/*.js ${PROJECT_SOURCE_DIR}/web/*.css
  ${PROJECT_SOURCE_DIR}/web/*.svg)
set(MECANUM_CONSOLE_CPP ${CMAKE_CURRENT_BINARY_DIR}/console_assets.cpp)
add_custom_command(
  OUTPUT ${MECANUM_CONSOLE_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUT=${MECANUM_CONSOLE_CPP} -DDIR=${PROJECT_SOURCE_DIR}/web
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_files.cmake
  DEPENDS ${MECANUM_CONSOLE_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_files.cmake
  COMMENT "Embedding the operator console (web/)"
  VERBATIM)
target_sources(mecanum_api PRIVATE ${MECANUM_CONSOLE_CPP})
