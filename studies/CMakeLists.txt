# studies: the papers' benchmark studies on the virtual lab (the pendulum's EKF-K against EKF-D
# at several speeds; the full body's EKF-D), run by `myolive bench-*` and the tests.
add_library(myolive_studies STATIC pendulum_study.cc full_body_study.cc)
target_include_directories(myolive_studies PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(myolive_studies PUBLIC myolive_drivers myolive_pipeline PRIVATE myolive_warnings)
