add_library(pressrig_engine STATIC
  acquisition_filter.cpp
  limit_supervisor.cpp
  logged_press.cpp
  progress_estimate.cpp
  run_engine.cpp
  terminal_progress.cpp)
target_link_libraries(pressrig_engine PUBLIC pressrig_protocol pressrig_record pressrig_frame_types spdlog::spdlog)
