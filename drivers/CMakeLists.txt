# drivers: frame sources. virtual_lab: synthetic subjects with known truth.
add_library(myolive_drivers STATIC
  virtual_lab/motions.cc
  virtual_lab/virtual_lab.cc
  replay/forces_file.cc
  replay/kinematics_file.cc
  replay/c3d_trial.cc
  replay/replay_source.cc
  natnet/natnet.cc
  natnet/client.cc
  natnet/emulator.cc
  plates/plate_clock.cc
  plates/amti.cc
  virtual_lab/live_source.cc
  virtual_lab/pendulum.cc)
target_include_directories(myolive_drivers PUBLIC ${PROJECT_SOURCE_DIR})
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)
find_package(pugixml REQUIRED)
target_link_libraries(myolive_drivers PUBLIC myolive_biomech myolive_formats Boost::boost Threads::Threads
                      PRIVATE pugixml::pugixml myolive_warnings)
