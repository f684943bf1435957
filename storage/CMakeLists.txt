# files: OpenSim's TRC and MOT/STO text formats and C3D (readers and writers).
add_library(myolive_files STATIC opensim_files.cc c3d.cc)
target_include_directories(myolive_files PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(myolive_files PUBLIC Eigen3::Eigen PRIVATE myolive_warnings)

# store: the SQLite database (schema, migrations), the recorder, users and tokens.
find_package(SQLite3 REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
add_library(myolive_store STATIC database.cc users.cc recorder.cc trials.cc export.cc)
target_include_directories(myolive_store PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(myolive_store PUBLIC SQLite::SQLite3 myolive_proto myolive_files Threads::Threads
                      PRIVATE PkgConfig::SODIUM myolive_warnings)
