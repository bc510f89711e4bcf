add_subdirectory(mecanum)
