add_library(mvalign_io STATIC
  recording/session_recording.cpp
  transport/input_gate.cpp
  transport/frame_rate_check.cpp
  transport/stream_monitor.cpp
  transport/topics.cpp
  wire/describe.cpp
  wire/envelope_codec.cpp
  ${MVALIGN_BFBS_SOURCE})
target_link_libraries(mvalign_io PUBLIC mvalign_core mvalign_formats mvalign_proto PRIVATE mvalign_warnings)
add_dependencies(mvalign_io mvalign_bfbs_gen)
set_source_files_properties(${MVALIGN_BFBS_SOURCE} PROPERTIES GENERATED TRUE SKIP_PRECOMPILE_HEADERS ON)

# The ZeroMQ ends of every stream (publisher, input hub): shared by mvalignd, the replayer and capture.
add_library(mvalign_transport STATIC transport/curve_keys.cpp transport/input_hub.cpp transport/publisher.cpp transport/zap_authenticator.cpp)
target_link_libraries(mvalign_transport PUBLIC mvalign_io PkgConfig::ZMQ PRIVATE mvalign_warnings)

# Capture sources behind one FrameSource (V4L2 always; GStreamer and Aravis by option).
add_library(mvalign_capture STATIC capture/frame_source.cpp capture/frame_encoder.cpp capture/v4l2_source.cpp capture/v4l2_timing.cpp)
target_link_libraries(mvalign_capture PUBLIC mvalign_core mvalign_transport opencv_core PRIVATE opencv_imgproc opencv_imgcodecs mvalign_warnings)
if(MVALIGN_WITH_GST)
  pkg_check_modules(GST REQUIRED IMPORTED_TARGET gstreamer-1.0 gstreamer-app-1.0 gstreamer-video-1.0)
  target_sources(mvalign_capture PRIVATE capture/gst_source.cpp)
  target_link_libraries(mvalign_capture PRIVATE PkgConfig::GST)
endif()
if(MVALIGN_WITH_ARAVIS)
  pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET aravis-0.8)
  target_sources(mvalign_capture PRIVATE capture/aravis_source.cpp)
  target_link_libraries(mvalign_capture PRIVATE PkgConfig::ARAVIS)
endif()
target_compile_definitions(mvalign_capture PRIVATE MVALIGN_WITH_GST=$<BOOL:${MVALIGN_WITH_GST}> MVALIGN_WITH_ARAVIS=$<BOOL:${MVALIGN_WITH_ARAVIS}>)

# The sync box's host side: its protocol decoder, clock model and link (any byte transport:
# libusb, serial, sockets). The protocol and framing are the firmware's own C (one source).
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
add_library(mvalign_syncbox STATIC syncbox/box_clock_model.cpp syncbox/syncbox_decoder.cpp syncbox/syncbox_link.cpp
  syncbox/stream_transport.cpp syncbox/usb_transport.cpp)
target_link_libraries(mvalign_syncbox PUBLIC mvalign_core syncbox_core PRIVATE PkgConfig::LIBUSB mvalign_warnings)
