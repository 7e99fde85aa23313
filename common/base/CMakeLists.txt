# vsgrasp_base: header-only; VSGRASP_DEMAND (a developer's promise) and
# VSGRASP_THROW_UNLESS (a check of user input), assert.h.
vsgrasp_library(vsgrasp_base INTERFACE)
vsgrasp_export(vsgrasp_base base HEADERS assert.h)
