# vsgrasp-sim settings (simulator/sim_settings.h)
# --fast --sync: a tick fails when a process has not acknowledged it after this [s]
sync_timeout_s: 10.0
# ... its first tick, after this [s]
sync_startup_timeout_s: 60.0
# --realtime: a frame published later than its slot plus this counts as late [s]
late_frame_margin_s: 0.005
# --fast: SIM_CLOCK only on multiples of this, and on ticks that publish (0: every tick) [ms]
clock_every_ms: 0
# at SCHED_FIFO: busier than this for 3 s in a row, back to normal priority (0: never)
rt_overload_busy_fraction: 0.75
