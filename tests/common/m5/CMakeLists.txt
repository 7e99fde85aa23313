vsgrasp_test(m5_host_codec_test host_codec_test.cc vsgrasp_m5)
vsgrasp_test(m5_module_codec_test module_codec_test.cc vsgrasp_m5)
# Checked against the LCM status constants, which copy the state word bit for bit.
vsgrasp_test(m5_state_word_test state_word_test.cc vsgrasp_m5 vsgrasp_lcmtypes)
