# formats: the lab's file formats, read and written: OpenSim's TRC and MOT/STO text tables and
# C3D. No database, no server: drivers and tools use them alone.
add_library(myolive_formats STATIC opensim_files.cc c3d.cc)
target_include_directories(myolive_formats PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(myolive_formats PUBLIC Eigen3::Eigen PRIVATE myolive_warnings)
