# The schema of everything that crosses a boundary (package myolive.v1).
set(PROTOS myolive/v1/model.proto myolive/v1/info.proto myolive/v1/subject.proto
           myolive/v1/summary.proto myolive/v1/live.proto myolive/v1/server.proto)
set(GEN_DIR ${CMAKE_CURRENT_BINARY_DIR})
set(SRCS)
foreach(p ${PROTOS})
  get_filename_component(stem ${p} NAME_WE)
  get_filename_component(dir ${p} DIRECTORY)
  set(cc ${GEN_DIR}/${dir}/${stem}.pb.cc)
  set(h ${GEN_DIR}/${dir}/${stem}.pb.h)
  add_custom_command(
    OUTPUT ${cc} ${h}
    COMMAND protobuf::protoc --cpp_out=${GEN_DIR} -I ${CMAKE_CURRENT_SOURCE_DIR}
            ${CMAKE_CURRENT_SOURCE_DIR}/${p}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${p} protobuf::protoc
    COMMENT "protoc ${p}")
  list(APPEND SRCS ${cc})
endforeach()
add_library(myolive_proto STATIC ${SRCS})
target_include_directories(myolive_proto PUBLIC ${GEN_DIR})
target_link_libraries(myolive_proto PUBLIC protobuf::libprotobuf)
