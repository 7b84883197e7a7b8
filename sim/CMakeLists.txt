# The session synthesiser (performers, cameras, detectors, sessions, files) and the replayer.
add_library(mvalign_sim STATIC camera/camera_rig.cpp camera/observe.cpp session/session.cpp session/session_files.cpp session/sync_box_bytes.cpp session/video_clock.cpp render/body_capsules.cpp render/renderer.cpp performer/body_model.cpp performer/clip_chain.cpp performer/procedural_performer.cpp
  performer/taiji_performer.cpp performer/taiji_routine.cpp)
target_include_directories(mvalign_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mvalign_sim PUBLIC mvalign_core mvalign_formats mvalign_io mvalign_syncbox opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_videoio mvalign_warnings)

# Replay over ZeroMQ (faults are pure; the replayer owns the socket).
add_library(mvalign_replay STATIC replay/faults.cpp replay/replayer.cpp)
target_include_directories(mvalign_replay PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mvalign_replay PUBLIC mvalign_io PRIVATE mvalign_transport mvalign_warnings)

add_library(mvalign_sim_app STATIC app/replay_command.cpp app/synth_command.cpp)
target_link_libraries(mvalign_sim_app PUBLIC mvalign_sim mvalign_replay PRIVATE mvalign_warnings)
add_executable(mvalign-sim app/mvalign_sim_main.cpp)
target_link_libraries(mvalign-sim PRIVATE mvalign_sim_app mvalign_warnings)
