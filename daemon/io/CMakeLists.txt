add_library(mvalign_io STATIC
  recording/session_recording.cpp
  transport/stream_monitor.cpp
  transport/topics.cpp
  wire/describe.cpp
  wire/envelope_codec.cpp
  ${MVALIGN_BFBS_SOURCE})
target_link_libraries(mvalign_io PUBLIC mvalign_core mvalign_formats mvalign_proto PRIVATE mvalign_warnings)
add_dependencies(mvalign_io mvalign_bfbs_gen)
set_source_files_properties(${MVALIGN_BFBS_SOURCE} PROPERTIES GENERATED TRUE SKIP_PRECOMPILE_HEADERS ON)

# The ZeroMQ ends of every stream (publisher, input hub): shared by mvalignd, the replayer and capture.
add_library(mvalign_transport STATIC transport/input_hub.cpp transport/publisher.cpp)
target_link_libraries(mvalign_transport PUBLIC mvalign_io PkgConfig::ZMQ PRIVATE mvalign_warnings)
