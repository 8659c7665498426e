add_library(pressrig_frame_types STATIC frame_types.cpp)
