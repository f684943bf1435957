# Benchmarks report; they do not pass or fail. Built with the tests, run by hand:
#   build/bin/myolive_bench
find_package(benchmark REQUIRED)
add_executable(myolive_bench kinematics_bench.cc dynamics_bench.cc ekf_bench.cc muscles_bench.cc
               drivers_bench.cc ekf_d_bench.cc)
target_link_libraries(myolive_bench PRIVATE myolive_models myolive_drivers myolive_studies simbody_tree
                      benchmark::benchmark_main)

add_executable(myolive_server_bench server_bench.cc)
target_link_libraries(myolive_server_bench PRIVATE myolive_api myolive_drivers myolive_models)

add_executable(myolive_storage_bench storage_bench.cc)
target_link_libraries(myolive_storage_bench PRIVATE myolive_store benchmark::benchmark_main)

# The live stream while other clients fetch frames, download exports and guess passwords.
add_executable(myolive_server_contention server_contention.cc)
target_link_libraries(myolive_server_contention PRIVATE myolive_api myolive_drivers myolive_models)

# 20 clients fetching 2-s chunks of a pushed trial from a review server on a PostgreSQL archive.
add_executable(myolive_review_throughput review_throughput.cc)
target_link_libraries(myolive_review_throughput PRIVATE myolive_api myolive_drivers myolive_models)
