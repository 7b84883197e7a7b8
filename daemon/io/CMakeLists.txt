add_library(mvalign_io STATIC
  wire/describe.cpp
  wire/envelope_codec.cpp)
target_link_libraries(mvalign_io PUBLIC mvalign_core mvalign_proto PRIVATE mvalign_warnings)
