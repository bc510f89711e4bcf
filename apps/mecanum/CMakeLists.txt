add_executable(mecanum main.cpp)
target_link_libraries(mecanum PRIVATE mecanum_control CLI11::CLI11 fmt::fmt)
