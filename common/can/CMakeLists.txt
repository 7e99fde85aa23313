# vsgrasp_can_frame: the classic CAN frame (can_frame.h), its candump -L text
# (candump.h) and its bits on the wire (bus_load.h). Pure, no I/O: the M5 codec
# links it without the transports.
vsgrasp_library(vsgrasp_can_frame candump.cc bus_load.cc)
target_link_libraries(vsgrasp_can_frame PUBLIC vsgrasp_base)
