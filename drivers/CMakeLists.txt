# The real robot's hardware drivers: one process folder each, on common/ and
# lcmtypes/ only (tests/layering keeps drivers/ and simulator/ apart).
add_subdirectory(arm)
