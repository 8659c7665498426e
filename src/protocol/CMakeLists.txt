# Protocol model: units parser, protocol files, validation and the stage-plan compiler.
add_library(pressrig_protocol STATIC
  ../units/units.cpp
  compile.cpp
  condition.cpp
  diagnostic.cpp
  display.cpp
  field_reader.cpp
  json_locator.cpp
  json_text.cpp
  load_protocol.cpp
  plan_summary.cpp
  sha256.cpp
  stage_compiler.cpp
  stage_plan.cpp
  text_file.cpp
)
target_link_libraries(pressrig_protocol PUBLIC nlohmann_json::nlohmann_json pressrig_frame_types)

# `pressrig validate`, linked into the CLI by the lead.
add_library(pressrig_cmd_validate STATIC ../cli/cmd_validate.cpp)
target_link_libraries(pressrig_cmd_validate PUBLIC pressrig_protocol)
