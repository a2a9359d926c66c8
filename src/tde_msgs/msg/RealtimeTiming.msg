# Timing of the simulator in real-time mode, published on /puma_sim/timing once per
# `timing_period` of wall time. Counters are totals since the start; the arrays hold the
# samples of the window since the previous message, so a reader that keeps every message
# has every sample of the run.

std_msgs/Header header            # stamp: simulated time at the end of the window
float64 window                    # s of wall time covered by this message
uint64 steps                      # control periods stepped
uint64 commands                   # valid commands received
uint64 answered                   # states whose command arrived before the next step
uint64 late                       # states whose command had not arrived by the next step
uint64 timeouts                   # periods stepped with zero torque (command_timeout)
uint64 overruns                   # periods that started later than one period after the last
# Wall time from publishing a state to receiving the first command after it, s (one per
# state answered in the window, on time or late).
float64[] latency
# Wall time between consecutive state publications, s.
float64[] publish_interval
