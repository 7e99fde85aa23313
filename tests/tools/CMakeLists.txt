vsgrasp_test(kin_cli_test kin_cli_test.cc)
add_dependencies(kin_cli_test vsgrasp-kin)
vsgrasp_test(handeye_cli_test handeye_cli_test.cc vsgrasp_math nlohmann_json::nlohmann_json)
add_dependencies(handeye_cli_test vsgrasp-handeye)
