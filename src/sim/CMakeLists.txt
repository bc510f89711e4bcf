add_library(mecanum_sim STATIC
  vehicle_firmware.cpp
  vehicle_model.cpp
  sonar_bus_model.cpp
  sonar_pin_bus.cpp
  tracker_model.cpp
  link_model.cpp
  lockstep_world.cpp
  sonar_model.cpp
  shared_hall.cpp
  tracker_api.cpp)
target_include_directories(mecanum_sim PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(mecanum_sim PUBLIC mecanum_fw_core mecanum_kinematics mecanum_control mecanum_planning PRIVATE fmt::fmt nlohmann_json::nlohmann_json)
# Processor in the loop: the real AVR binary as the vehicle's firmware (avr_firmware.hpp).
if(MECANUM_PIL)
  target_sources(mecanum_sim PRIVATE avr_firmware.cpp)
  target_compile_definitions(mecanum_sim PRIVATE MECANUM_PIL=1)
  target_link_libraries(mecanum_sim PRIVATE PkgConfig::SIMAVR elf)
endif()

# The real-time server: the same models behind HTTP and a pty.
add_library(mecanum_sim_server STATIC sim_world_server.cpp)
target_include_directories(mecanum_sim_server PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(mecanum_sim_server PUBLIC mecanum_sim mecanum_io PRIVATE mecanum_report fmt::fmt)

# The simulated lab as a backend of the vehicle service (mecanum serve --sim).
add_library(mecanum_sim_backend STATIC sim_backend.cpp)
target_include_directories(mecanum_sim_backend PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(mecanum_sim_backend PUBLIC mecanum_sim PRIVATE fmt::fmt)
