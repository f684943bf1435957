# store: the SQLite and PostgreSQL databases (schema, migrations), the recorder, users and tokens.
find_package(SQLite3 REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
pkg_check_modules(PQ REQUIRED IMPORTED_TARGET libpq)
add_library(myolive_store STATIC database.cc postgres.cc archive.cc users.cc recorder.cc trials.cc export.cc gait_tables.cc)
target_include_directories(myolive_store PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(myolive_store PUBLIC SQLite::SQLite3 myolive_proto myolive_formats myolive_biomech Threads::Threads
                      PRIVATE PkgConfig::SODIUM PkgConfig::PQ myolive_warnings)
