# The session synthesiser (performers, cameras, detectors) and, later, the replayer.
add_library(mvalign_sim STATIC camera/camera_rig.cpp camera/observe.cpp session/session.cpp session/session_files.cpp session/video_clock.cpp render/body_capsules.cpp render/renderer.cpp performer/body_model.cpp performer/procedural_performer.cpp
  performer/taiji_performer.cpp performer/taiji_routine.cpp)
target_include_directories(mvalign_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mvalign_sim PUBLIC mvalign_core mvalign_formats mvalign_io opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_videoio mvalign_warnings)

add_library(mvalign_sim_app STATIC app/synth_command.cpp)
target_link_libraries(mvalign_sim_app PUBLIC mvalign_sim PRIVATE mvalign_warnings)
add_executable(mvalign-sim app/mvalign_sim_main.cpp)
target_link_libraries(mvalign-sim PRIVATE mvalign_sim_app mvalign_warnings)
