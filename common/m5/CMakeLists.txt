# vsgrasp_m5: the Schunk PowerCube M5 protocol codec (docs/hardware.md §1), both
# directions: protocol.h (ids, commands, modes, parameters), state_word.h (the state
# word and short state, named), host_codec.h (a driver's requests and the modules'
# replies), module_codec.h (the simulator's side). Pure: no I/O, no heap in encode
# and decode; it links only the CAN frame (vsgrasp_can_frame), not the transports.
vsgrasp_library(vsgrasp_m5 protocol.cc state_word.cc decode_error.cc host_codec.cc
  module_codec.cc)
target_link_libraries(vsgrasp_m5 PUBLIC vsgrasp_base vsgrasp_can_frame)
vsgrasp_export(vsgrasp_m5 m5 HEADERS decode_error.h host_codec.h module_codec.h protocol.h state_word.h wire.h)
