vsgrasp_test(candump_test candump_test.cc vsgrasp_can_frame)
vsgrasp_test(bus_load_test bus_load_test.cc vsgrasp_can_frame)
vsgrasp_test(slcan_codec_test slcan_codec_test.cc vsgrasp_can)
vsgrasp_test(slcan_stream_test slcan_stream_test.cc vsgrasp_can)
vsgrasp_test(slcan_adapter_test slcan_adapter_test.cc vsgrasp_can)
# End to end over a pseudo-terminal: SlcanBus against SlcanAdapter in a thread.
vsgrasp_test(slcan_bus_test slcan_bus_test.cc vsgrasp_can Threads::Threads)
vsgrasp_test(socketcan_test socketcan_test.cc vsgrasp_can)
vsgrasp_test(open_can_bus_test open_can_bus_test.cc vsgrasp_can)
