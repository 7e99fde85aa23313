# vsgrasp_can_frame: the classic CAN frame (can_frame.h), its candump -L text
# (candump.h) and its bits on the wire (bus_load.h). Pure, no I/O: the M5 codec
# links it without the transports.
vsgrasp_library(vsgrasp_can_frame candump.cc bus_load.cc)
target_link_libraries(vsgrasp_can_frame PUBLIC vsgrasp_base)
vsgrasp_export(vsgrasp_can_frame can_frame HEADERS bus_load.h can_frame.h candump.h)

# vsgrasp_can: CAN transports behind one interface (can_bus.h): SocketCAN
# (socketcan_bus.h, socketcan_frame.h) and serial-line SLCAN (slcan_bus.h on the pure
# slcan_codec.h and slcan_stream.h; slcan_adapter.h is the adapter's end, which the
# simulator plays), chosen by a spec string (open_can_bus.h).
vsgrasp_library(vsgrasp_can slcan_codec.cc slcan_stream.cc slcan_adapter.cc slcan_bus.cc
  socketcan_frame.cc socketcan_bus.cc open_can_bus.cc)
target_link_libraries(vsgrasp_can PUBLIC vsgrasp_can_frame vsgrasp_serial)
vsgrasp_export(vsgrasp_can can HEADERS
  can_bus.h open_can_bus.h slcan_adapter.h slcan_bus.h slcan_codec.h slcan_stream.h socketcan_bus.h socketcan_frame.h)
