find_package(benchmark REQUIRED)
add_executable(mecanum-bench bench_trajectory.cpp)
target_link_libraries(mecanum-bench PRIVATE mecanum_trajectory mecanum_kinematics benchmark::benchmark_main)
