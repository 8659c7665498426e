# The simulated frame as a wire-protocol server: session logic only (standard library), no transport.
# The Asio accept / pty loop that feeds it lives in drivers/wire/ (pressrig_wire_listener).
add_library(pressrig_sim_server STATIC frame_session.cpp)
target_link_libraries(pressrig_sim_server PUBLIC pressrig_sim pressrig_wire_codec)
