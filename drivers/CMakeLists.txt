# The real robot's drivers: processes that speak the lcmtypes protocol to the
# hardware, as vsgrasp-sim does to its models (docs/hardware.md §6). Each uses
# lcmtypes/ and common/ only, never the simulator nor another process.
#
#   base/   vsgrasp-base-driver   the tracked base over a serial line (ARCOS)
add_subdirectory(base)
