# vsgrasp_arcos: the ARCOS serial protocol as a pure codec, no I/O: packet
# framing and checksum (packet.h), client commands and the robot side's decoder
# (commands.h), status SIPs (sip.h) and their odometry (sip_odometry.h), the
# SYNC2 reply (sync2_reply.h), the byte-stream parser (stream_parser.h), the
# connect state machine (connect_sequence.h), and the BaseProtocol interface a
# base driver uses (base_protocol.h) with its ARCOS implementation
# (arcos_protocol.h). The base driver and the simulator's hardware-in-the-loop
# mode both use it.
vsgrasp_library(vsgrasp_arcos packet.cc commands.cc sip.cc sip_odometry.cc sync2_reply.cc
  stream_parser.cc connect_sequence.cc arcos_protocol.cc)
target_link_libraries(vsgrasp_arcos PUBLIC vsgrasp_base)
vsgrasp_export(vsgrasp_arcos arcos HEADERS
  arcos_protocol.h base_protocol.h commands.h connect_sequence.h packet.h sip.h sip_odometry.h stream_parser.h sync2_reply.h)
