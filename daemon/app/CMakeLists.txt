# The CLI's commands (align, eval, inspect, overlay, sample: also used by the tests) and the `mvalign` program.
add_library(mvalign_app STATIC align_command.cpp alignment_output.cpp inspect.cpp overlay_video.cpp plots.cpp sample_session.cpp triangulate_command.cpp)
target_link_libraries(mvalign_app PUBLIC mvalign_formats mvalign_align mvalign_io mvalign_sim PRIVATE opencv_imgproc opencv_imgcodecs opencv_videoio mvalign_warnings)

add_executable(mvalign mvalign_main.cpp)
target_link_libraries(mvalign PRIVATE mvalign_app mvalign_warnings)

# The live daemon.
add_library(mvalign_daemon STATIC daemon/daemon.cpp daemon/daemon_config.cpp daemon/marker_joints.cpp)
target_link_libraries(mvalign_daemon PUBLIC mvalign_formats mvalign_align mvalign_io PRIVATE mvalign_transport mvalign_warnings)
add_executable(mvalignd mvalignd_main.cpp)
target_link_libraries(mvalignd PRIVATE mvalign_daemon mvalign_warnings)

# mvalign-capture: one camera (GStreamer, Aravis, V4L2) published as VideoFrames.
add_library(mvalign_capture_app STATIC capture/capture_config.cpp capture/capture_session.cpp)
target_link_libraries(mvalign_capture_app PUBLIC mvalign_capture mvalign_formats mvalign_io PRIVATE mvalign_transport mvalign_warnings)
add_executable(mvalign-capture mvalign_capture_main.cpp)
target_link_libraries(mvalign-capture PRIVATE mvalign_capture_app mvalign_warnings)

# mvalign-syncbox: the USB sync box's edges published as SyncEvents.
add_library(mvalign_syncbox_app STATIC syncbox/syncbox_config.cpp syncbox/syncbox_session.cpp)
target_link_libraries(mvalign_syncbox_app PUBLIC mvalign_syncbox mvalign_formats mvalign_io PRIVATE mvalign_transport mvalign_warnings)
add_executable(mvalign-syncbox mvalign_syncbox_main.cpp)
target_link_libraries(mvalign-syncbox PRIVATE mvalign_syncbox_app mvalign_warnings)
