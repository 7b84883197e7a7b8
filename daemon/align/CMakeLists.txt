# Pure algorithms: Eigen + OpenCV core/calib3d only; no sockets, threads, files or clocks.
add_library(mvalign_align STATIC
  clean/keypoint_cleaner.cpp
  options_table.cpp
  online/camera_step.cpp
  online/camera_tracker.cpp
  online/commit_ledger.cpp
  online/loss_monitor.cpp
  online/mocap_buffer.cpp
  online/online_aligner.cpp
  online/window_step.cpp
  online/acquire_step.cpp
  online/linear_warp_lock.cpp
  online/counter_vote.cpp
  online/led_code_reader.cpp
  online/sync_clock.cpp
  pipeline/align_context.cpp
  pipeline/camera_warp_rounds.cpp
  pipeline/credibility.cpp
  pipeline/frame_joints.cpp
  pipeline/frame_offsets.cpp
  pipeline/offline_aligner.cpp
  pipeline/pairing.cpp
  pipeline/start_candidates.cpp
  pipeline/subframe_refine.cpp
  pipeline/subframe_shift.cpp
  pipeline/warp_tools.cpp
  spatial/camera_pose.cpp
  spatial/clamped_cost.cpp
  spatial/frame_offset.cpp
  temporal/cca.cpp
  temporal/ctw.cpp
  temporal/dtw.cpp
  temporal/dtw_kernels.cpp
  temporal/global_offset.cpp
  temporal/robust_line.cpp
  triangulate.cpp)
target_link_libraries(mvalign_align PUBLIC mvalign_core PRIVATE opencv_core opencv_calib3d syncbox_core mvalign_warnings)
