# The real robot's drivers: processes that speak the lcmtypes protocol to the
# hardware, as vsgrasp-sim does to its models (docs/hardware.md §6). Each uses
# lcmtypes/ and common/ only, never the simulator nor another process
# (tests/layering keeps drivers/ and simulator/ apart).
#
#   arm/    vsgrasp-arm-driver    the PowerCube modules and the PG70 on M5 over CAN
#   base/   vsgrasp-base-driver   the tracked base over a serial line (ARCOS)
add_subdirectory(arm)
add_subdirectory(base)
