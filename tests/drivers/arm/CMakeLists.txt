# The arm driver (drivers/arm) against a scripted M5 bus (scripted_m5_bus.h).
vsgrasp_test(arm_driver_settings_test arm_driver_settings_test.cc vsgrasp_arm_driver)
vsgrasp_test(arm_bus_scheduler_test bus_scheduler_test.cc vsgrasp_arm_driver)
vsgrasp_test(arm_startup_test startup_test.cc vsgrasp_arm_driver)
vsgrasp_test(arm_driver_test arm_driver_test.cc vsgrasp_arm_driver)
# End to end over a pseudo-terminal: SlcanBus, the adapter and scripted modules in a
# thread, the process on LCM memq://; and the program's --probe.
vsgrasp_test(arm_driver_process_test arm_driver_process_test.cc vsgrasp_arm_driver_process
  Threads::Threads)
vsgrasp_benchmark(arm_bus_budget_benchmark bus_budget.cc vsgrasp_arm_driver)
