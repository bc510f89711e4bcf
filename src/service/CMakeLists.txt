# The vehicle service: mission engine, planning executor, the service loop and
# its session report. Knows the hardware only through service/vehicle_backend.hpp;
# it does not link the simulator (the simulated backend lives in src/sim).
add_library(mecanum_service STATIC
  state.cpp
  plan_executor.cpp
  mission_planner.cpp
  engine.cpp
  engine_safety.cpp
  engine_docking.cpp
  vehicle_service.cpp
  session_report.cpp)
target_include_directories(mecanum_service PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(mecanum_service
  PUBLIC mecanum_control mecanum_trajectory mecanum_planning mecanum_safety mecanum_io
  PRIVATE mecanum_report fmt::fmt nlohmann_json::nlohmann_json)

# The lab: the tracker over HTTP and the vehicle on a serial port.
add_library(mecanum_lab_backend STATIC lab_backend.cpp)
target_link_libraries(mecanum_lab_backend PUBLIC mecanum_service mecanum_io PRIVATE fmt::fmt)

# The control path must not be able to name the simulator (no ground truth by accident).
get_target_property(_service_deps mecanum_service LINK_LIBRARIES)
foreach(_forbidden mecanum_sim mecanum_sim_backend mecanum_sim_server)
  if(_forbidden IN_LIST _service_deps)
    message(FATAL_ERROR "mecanum_service must not link ${_forbidden}")
  endif()
endforeach()
