# biomech: the estimation library. Pure: no I/O, no Protobuf, no threads but the EKF-D's
# fork–join helper; depends on Eigen only.
find_package(Threads REQUIRED)
add_library(myolive_biomech STATIC
  biomech/model.cc
  biomech/kinematics.cc
  biomech/observability.cc
  biomech/body_parameters.cc
  biomech/equations_of_motion.cc
  biomech/inverse_dynamics.cc
  biomech/inverse_dynamics_derivatives.cc
  biomech/fixed_lag_smoother.cc
  biomech/force_plates.cc
  biomech/butterworth.cc
  biomech/ekf_k.cc
  biomech/ekf_d_process_model.cc
  biomech/ekf_d_schedule.cc
  biomech/ekf_d.cc
  biomech/pendulum_plant.cc
  biomech/full_body_plant.cc
  biomech/small_dense.cc
  biomech/fork_join.cc
  biomech/assignment.cc
  biomech/labeling.cc
  biomech/any_pose_labeling.cc
  biomech/scaling.cc
  biomech/muscles.cc
  biomech/static_optimization.cc
  biomech/muscle_analysis.cc
  biomech/clinical.cc
  biomech/gait_events.cc
  biomech/ground_support.cc
  biomech/gait_cycles.cc
  biomech/joint_centres.cc)
target_include_directories(myolive_biomech PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(myolive_biomech PUBLIC Eigen3::Eigen Threads::Threads PRIVATE myolive_warnings)

# models: model files (validated through the Protobuf schema) and the default model data.
# A data file compiled in as `const char SYMBOL[]` (build/server/NAME.cc; deploy/fuzz.sh uses it).
function(myolive_embed json name symbol)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/${name}.cc)
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DIN=${CMAKE_CURRENT_SOURCE_DIR}/${json} -DOUT=${out}
            -DSYMBOL=${symbol} -P ${PROJECT_SOURCE_DIR}/server/models/embed.cmake
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${json} ${PROJECT_SOURCE_DIR}/server/models/embed.cmake)
endfunction()
myolive_embed(models/fullbody18.json default_model_json kDefaultModelJson)
myolive_embed(models/gait2392_muscles.json default_muscles_json kDefaultMusclesJson)
find_package(pugixml REQUIRED)
add_library(myolive_models STATIC models/model_loader.cc models/osim_import.cc
            ${CMAKE_CURRENT_BINARY_DIR}/default_model_json.cc
            ${CMAKE_CURRENT_BINARY_DIR}/default_muscles_json.cc)
target_link_libraries(myolive_models PUBLIC myolive_biomech myolive_proto
                      PRIVATE pugixml::pugixml myolive_warnings)

# app: the command-line entry point.


# pipeline: the real-time loop's estimation state machine (tracker) on top of biomech.
find_package(Threads REQUIRED)
add_library(myolive_pipeline STATIC pipeline/tracker.cc pipeline/ekf_d_stage.cc pipeline/frame_loop.cc
            pipeline/runtime.cc pipeline/offline.cc pipeline/calibration.cc)
target_link_libraries(myolive_pipeline PUBLIC myolive_biomech myolive_proto Threads::Threads
                      PRIVATE myolive_warnings)

# api: the HTTP/WebSocket server (Boost.Beast, header-only).
find_package(Boost 1.74 REQUIRED)
add_library(myolive_api STATIC api/server.cc api/listener.cc api/http_session.cc api/websocket_session.cc
            api/shared_state.cc api/routes.cc api/http_util.cc api/live_service.cc api/login_limiter.cc
            api/worker_pool.cc api/reprocess.cc)
find_package(OpenSSL REQUIRED)
target_link_libraries(myolive_api PUBLIC myolive_pipeline myolive_store Boost::boost
                      PRIVATE OpenSSL::SSL OpenSSL::Crypto myolive_warnings)

add_executable(myolive app/main.cc app/model_info.cc app/synth.cc app/id.cc app/subject_file.cc
               app/offline.cc app/process.cc app/compare.cc app/bench.cc app/bench_pendulum.cc app/bench_body.cc app/serve.cc app/import_osim.cc
               app/user.cc app/export.cc app/natnet_emulate.cc)
target_link_libraries(myolive PRIVATE myolive_models myolive_drivers myolive_studies myolive_pipeline myolive_api
                      myolive_warnings)
# Where `serve` finds the built web client unless --web-root says otherwise.
target_compile_definitions(myolive PRIVATE MYOLIVE_WEB_DIST="${PROJECT_SOURCE_DIR}/web/dist")
