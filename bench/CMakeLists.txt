find_package(benchmark REQUIRED)
add_executable(mecanum-bench bench_trajectory.cpp bench_planning.cpp bench_sim.cpp bench_safety.cpp)
target_link_libraries(mecanum-bench PRIVATE mecanum_trajectory mecanum_planning mecanum_sim mecanum_safety mecanum_service benchmark::benchmark_main)
target_compile_definitions(mecanum-bench PRIVATE MECANUM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# OMPL is a benchmark peer only: linked here and nowhere else.
find_package(ompl QUIET)
mecanum_require_test_tool(OMPL_FOUND "OMPL (the planner comparison's peer)"
  "libompl-dev libboost-serialization-dev libboost-filesystem-dev libboost-system-dev")
if(OMPL_FOUND)
  add_executable(mecanum-compare-planners compare_planners.cpp)
  target_include_directories(mecanum-compare-planners SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
  target_link_libraries(mecanum-compare-planners PRIVATE mecanum_planning ${OMPL_LIBRARIES})
  target_compile_definitions(mecanum-compare-planners PRIVATE MECANUM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
