# The session synthesiser (performers, cameras, detectors) and, later, the replayer.
add_library(mvalign_sim STATIC camera/observe.cpp render/body_capsules.cpp performer/body_model.cpp performer/procedural_performer.cpp
  performer/taiji_performer.cpp performer/taiji_routine.cpp)
target_include_directories(mvalign_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mvalign_sim PUBLIC mvalign_core PRIVATE mvalign_warnings)
