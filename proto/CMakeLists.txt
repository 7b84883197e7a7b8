# C++ code is generated at build time by the installed flatc: the generated header asserts the
# exact FlatBuffers version, so it must match the installed headers (never commit it).
set(MVALIGN_SCHEMA ${CMAKE_CURRENT_SOURCE_DIR}/mvalign.fbs)
set(MVALIGN_PROTO_GEN ${CMAKE_CURRENT_BINARY_DIR}/gen)
add_custom_command(
  OUTPUT ${MVALIGN_PROTO_GEN}/mvalign_generated.h
  COMMAND ${FLATC} --cpp --scoped-enums -o ${MVALIGN_PROTO_GEN} ${MVALIGN_SCHEMA}
  DEPENDS ${MVALIGN_SCHEMA}
  COMMENT "flatc: generating C++ for mvalign.fbs")
add_custom_target(mvalign_proto_gen DEPENDS ${MVALIGN_PROTO_GEN}/mvalign_generated.h)

add_library(mvalign_proto INTERFACE)
add_dependencies(mvalign_proto mvalign_proto_gen)
target_include_directories(mvalign_proto INTERFACE ${MVALIGN_PROTO_GEN})
target_link_libraries(mvalign_proto INTERFACE flatbuffers::flatbuffers)

set(MVALIGN_SCHEMA ${MVALIGN_SCHEMA} PARENT_SCOPE)
set(MVALIGN_SCHEMA_BASELINE ${CMAKE_CURRENT_SOURCE_DIR}/baseline/mvalign.fbs PARENT_SCOPE)

# The binary schema (.bfbs) goes into every recording's Schema record (MCAP's flatbuffer profile),
# compiled into the io library as a byte array.
add_custom_command(
  OUTPUT ${MVALIGN_PROTO_GEN}/mvalign_bfbs.cpp
  COMMAND ${FLATC} --binary --schema -o ${MVALIGN_PROTO_GEN} ${MVALIGN_SCHEMA}
  COMMAND ${CMAKE_COMMAND} -DINPUT=${MVALIGN_PROTO_GEN}/mvalign.bfbs -DOUTPUT=${MVALIGN_PROTO_GEN}/mvalign_bfbs.cpp
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_bytes.cmake
  DEPENDS ${MVALIGN_SCHEMA} ${CMAKE_CURRENT_SOURCE_DIR}/embed_bytes.cmake
  COMMENT "flatc: binary schema of mvalign.fbs for recordings")
set(MVALIGN_BFBS_SOURCE ${MVALIGN_PROTO_GEN}/mvalign_bfbs.cpp PARENT_SCOPE)
add_custom_target(mvalign_bfbs_gen DEPENDS ${MVALIGN_PROTO_GEN}/mvalign_bfbs.cpp)
