add_executable(ect main.cpp)
target_link_libraries(ect PRIVATE ect::ect CLI11::CLI11)
target_compile_options(ect PRIVATE ${ECT_WARNINGS})
