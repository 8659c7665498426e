# The wire protocol. pressrig_wire_codec: framing and messages, standard library only (the frame server in
# sim/wire_server links it too). pressrig_wire: transports (Boost.Asio TCP and serial) and the wire driver.
# pressrig_wire_listener: the Asio accept / pty loop that feeds a sim::FrameSession (used by `pressrig sim`).
add_library(pressrig_wire_codec STATIC
  line_framing.cpp
  wire_text.cpp
  wire_names.cpp
  wire_encode.cpp
  wire_decode.cpp
)
target_link_libraries(pressrig_wire_codec PUBLIC pressrig_frame_types)

# sim/wire_server is added from here because the frame server needs the codec; sim/CMakeLists.txt is the lead's.
add_subdirectory(${PROJECT_SOURCE_DIR}/sim/wire_server ${CMAKE_BINARY_DIR}/sim/wire_server)

add_library(pressrig_wire STATIC asio_transports.cpp wire_press.cpp wire_uri.cpp)
target_link_libraries(pressrig_wire PUBLIC pressrig_wire_codec Boost::headers Threads::Threads)

add_library(pressrig_wire_listener STATIC frame_listener.cpp)
target_link_libraries(pressrig_wire_listener PUBLIC pressrig_sim_server Boost::headers Threads::Threads)
