vsgrasp_test(settings_test settings_test.cc vsgrasp_io)
