# The ground floor: code every process may use. It depends only on lcmtypes/
# and on third-party libraries, never on a process or a tool.
#
#   base/            vsgrasp_base        developer asserts and user-input checks
#   math/            vsgrasp_math        the math core (docs/method.md §2-§4), Eigen only
#   handeye_opencv/  vsgrasp_handeye_opencv  OpenCV's hand-eye methods, all methods side by side
#   runtime/         vsgrasp_runtime     the process runtime on LCM (URL, drain, signals,
#                                        heartbeats, clocks, publishing thread)
#   io/              vsgrasp_io          strict parsing, pose JSON, camera files, image messages
#   mark/            vsgrasp_mark        the mark's geometry, rendering and payload codec
#   serial/          vsgrasp_serial      a raw-mode serial device and a pseudo-terminal pair
#   can/             vsgrasp_can_frame   the CAN frame, its candump text, its bits on the wire
#                    vsgrasp_can         CAN transports behind one interface: SocketCAN, SLCAN
#   m5/              vsgrasp_m5          the PowerCube M5 protocol codec, both directions, no I/O
#   arcos/           vsgrasp_arcos       the ARCOS base protocol as a pure codec (packets,
#                                        commands, SIPs, stream parser, connect sequence) and
#                                        the BaseProtocol interface a base driver uses
#   task/            vsgrasp_task_progress  how far a task got and how it ended, from
#                                        SERVO_STATUS (the episode judge and vsgrasp-task)
add_subdirectory(base)
add_subdirectory(math)
add_subdirectory(handeye_opencv)
add_subdirectory(runtime)
add_subdirectory(io)
add_subdirectory(mark)
add_subdirectory(serial)
add_subdirectory(can)
add_subdirectory(m5)
add_subdirectory(arcos)
add_subdirectory(task)
