add_executable(mecanum
  main.cpp
  cli_util.cpp
  cmd_traj.cpp
  cmd_plan.cpp
  cmd_kinematics.cpp
  cmd_legacy.cpp
  cmd_demo.cpp
  cmd_sim_world.cpp
  cmd_tracker.cpp
  cmd_sim.cpp
  cmd_run.cpp
  cmd_serve.cpp
  cmd_fleet_sim.cpp
  fleet_bench.cpp
  cmd_identify.cpp
  session.cpp)
target_link_libraries(mecanum PRIVATE
  mecanum_control mecanum_trajectory mecanum_planning mecanum_report mecanum_sim_server
  mecanum_service mecanum_lab_backend mecanum_sim_backend mecanum_api mecanum_vda5050
  CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)
target_compile_definitions(mecanum PRIVATE MECANUM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
