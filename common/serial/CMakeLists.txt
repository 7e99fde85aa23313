# vsgrasp_serial: a raw-mode serial device with poll timeouts (serial_port.h) and a
# pseudo-terminal pair (pseudo_terminal.h). The CAN adapter (SLCAN) and the base's
# ARCOS driver read and write through it; tests and the simulator's
# hardware-in-the-loop mode use the pseudo-terminal as the wire.
vsgrasp_library(vsgrasp_serial serial_port.cc pseudo_terminal.cc)
vsgrasp_export(vsgrasp_serial serial HEADERS pseudo_terminal.h serial_port.h)
