find_package(GTest REQUIRED)

# One test executable per component; the source files mirror the source tree.
add_executable(biomech_tests
  biomech/kinematics_test.cc
  biomech/model_test.cc
  alloc_counter.cc)
target_link_libraries(biomech_tests PRIVATE myolive_models GTest::gtest_main myolive_warnings)
gtest_discover_tests(biomech_tests DISCOVERY_TIMEOUT 60)

add_executable(models_tests models/model_loader_test.cc)
target_link_libraries(models_tests PRIVATE myolive_models GTest::gtest_main myolive_warnings)
gtest_discover_tests(models_tests DISCOVERY_TIMEOUT 60)

add_test(NAME cli_model_info COMMAND ${CMAKE_COMMAND} -DMYOLIVE=$<TARGET_FILE:myolive>
         -P ${CMAKE_CURRENT_SOURCE_DIR}/app/model_info_test.cmake)

add_subdirectory(bench)
