# The link graph is the architecture: align -> core; formats -> core; io -> core + proto;
# app wires concrete pieces together.
add_subdirectory(core)
add_subdirectory(align)
add_subdirectory(formats)
add_subdirectory(io)
add_subdirectory(app)
