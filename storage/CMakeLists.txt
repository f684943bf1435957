# files: OpenSim's TRC and MOT/STO text formats (readers and writers).
add_library(myolive_files STATIC opensim_files.cc)
target_include_directories(myolive_files PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(myolive_files PUBLIC Eigen3::Eigen PRIVATE myolive_warnings)
