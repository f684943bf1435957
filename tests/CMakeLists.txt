find_package(GTest REQUIRED)
include(GoogleTest)

# Real recordings beside the project (tests/shared_data.h); MYOLIVE_SHARED_DATA overrides.
add_compile_definitions(MYOLIVE_DEFAULT_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
include_directories(${PROJECT_SOURCE_DIR})
find_package(Simbody REQUIRED CONFIG)
find_package(pugixml REQUIRED)

# Simbody, the peer library of the dynamics cross-check. Its headers must be compiled without
# NDEBUG (Debian's 3.7 crashes in realizeTopology otherwise), so they stay in this one library.
add_library(simbody_tree STATIC biomech/simbody_tree.cc)
target_include_directories(simbody_tree PRIVATE ${Simbody_INCLUDE_DIR})
target_compile_options(simbody_tree PRIVATE -UNDEBUG -w)
# Simbody 3.7's headers predate C++20's rewritten comparison operators.
set_target_properties(simbody_tree PROPERTIES CXX_STANDARD 17)
target_link_libraries(simbody_tree PUBLIC myolive_biomech PRIVATE ${Simbody_LIBRARIES})

# One test executable per component; the source files mirror the source tree.
add_executable(biomech_tests
  biomech/kinematics_test.cc
  biomech/clinical_test.cc
  biomech/gait_events_test.cc
  biomech/gait_cycles_test.cc
  biomech/model_test.cc
  biomech/inverse_dynamics_test.cc
  biomech/equations_of_motion_test.cc
  biomech/inverse_dynamics_derivatives_test.cc
  biomech/body_parameters_test.cc
  biomech/ekf_k_test.cc
  biomech/labeling_test.cc
  biomech/muscles_test.cc
  biomech/static_optimization_test.cc
  biomech/full_body_plant_test.cc
  biomech/small_dense_test.cc
  biomech/fork_join_test.cc
  biomech/fixed_lag_smoother_test.cc
  alloc_counter.cc)
target_link_libraries(biomech_tests PRIVATE myolive_models simbody_tree GTest::gtest_main
                      myolive_warnings)
gtest_discover_tests(biomech_tests DISCOVERY_TIMEOUT 60)

# The estimation library against the virtual lab's truth (plates, dynamics, muscles, the plant).
add_executable(biomech_vlab_tests biomech/force_plates_test.cc biomech/pendulum_test.cc
  biomech/muscles_gait_test.cc biomech/full_body_plant_vlab_test.cc)
target_link_libraries(biomech_vlab_tests PRIVATE myolive_drivers myolive_models GTest::gtest_main
                      myolive_warnings)
gtest_discover_tests(biomech_vlab_tests DISCOVERY_TIMEOUT 60)

# The papers' studies: the pendulum's and the full body's EKF-D.
add_executable(studies_tests studies/ekf_d_test.cc studies/full_body_ekfd_test.cc studies/ground_support_test.cc)
target_link_libraries(studies_tests PRIVATE myolive_studies myolive_models GTest::gtest_main myolive_warnings)
gtest_discover_tests(studies_tests DISCOVERY_TIMEOUT 60)

add_executable(models_tests models/model_loader_test.cc models/osim_import_test.cc)
target_link_libraries(models_tests PRIVATE myolive_models pugixml::pugixml GTest::gtest_main
                      myolive_warnings)
gtest_discover_tests(models_tests DISCOVERY_TIMEOUT 60)

add_executable(formats_tests formats/opensim_files_test.cc formats/c3d_test.cc)
target_link_libraries(formats_tests PRIVATE myolive_formats GTest::gtest_main myolive_warnings)
gtest_discover_tests(formats_tests DISCOVERY_TIMEOUT 60)

add_executable(storage_tests storage/database_test.cc storage/recorder_test.cc storage/export_test.cc
  storage/archive_test.cc)
# The C3D export is read back in lab terms by the drivers' C3D trial.
target_link_libraries(storage_tests PRIVATE myolive_store myolive_drivers GTest::gtest_main
                      myolive_warnings)
gtest_discover_tests(storage_tests DISCOVERY_TIMEOUT 60)

add_executable(drivers_tests drivers/virtual_lab_test.cc drivers/c3d_trial_test.cc
  drivers/natnet_test.cc drivers/natnet_stream_test.cc drivers/plate_clock_test.cc
  drivers/amti_test.cc drivers/replay_source_test.cc)
target_link_libraries(drivers_tests PRIVATE myolive_drivers myolive_pipeline myolive_models GTest::gtest_main
                      myolive_warnings)
gtest_discover_tests(drivers_tests DISCOVERY_TIMEOUT 60)

add_executable(pipeline_tests pipeline/tracker_test.cc alloc_counter.cc)
target_link_libraries(pipeline_tests PRIVATE myolive_pipeline myolive_drivers myolive_models
                      GTest::gtest_main myolive_warnings)
gtest_discover_tests(pipeline_tests DISCOVERY_TIMEOUT 60)

# The offline runner's file writers (server/app/offline.cc) for the test of clinical.sto.
add_executable(api_tests api/server_test.cc api/request_work_test.cc api/frame_paths_test.cc api/review_server_test.cc
               ${PROJECT_SOURCE_DIR}/server/app/offline.cc)
find_package(OpenSSL REQUIRED)
target_link_libraries(api_tests PRIVATE myolive_api myolive_drivers myolive_models OpenSSL::SSL
                      GTest::gtest_main myolive_warnings)
gtest_discover_tests(api_tests DISCOVERY_TIMEOUT 60)

add_executable(app_tests app/synth_id_test.cc app/process_c3d_test.cc app/calibration_test.cc
               app/gait_events_cli_test.cc app/archive_cli_test.cc
               app/treadmill_test.cc)
target_compile_definitions(app_tests PRIVATE MYOLIVE_BIN="$<TARGET_FILE:myolive>")
target_link_libraries(app_tests PRIVATE myolive_drivers myolive_pipeline myolive_models myolive_store GTest::gtest_main myolive_warnings)
add_dependencies(app_tests myolive)
gtest_discover_tests(app_tests DISCOVERY_TIMEOUT 60)

add_test(NAME layout_includes COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}
         -P ${CMAKE_CURRENT_SOURCE_DIR}/layout_test.cmake)

add_test(NAME cli_model_info COMMAND ${CMAKE_COMMAND} -DMYOLIVE=$<TARGET_FILE:myolive>
         -P ${CMAKE_CURRENT_SOURCE_DIR}/app/model_info_test.cmake)

add_subdirectory(bench)
