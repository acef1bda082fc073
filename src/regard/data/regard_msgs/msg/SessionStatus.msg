# A running session's live state for a console on another machine, sent a few times a second.
std_msgs/Header header
float64 t              # session time now, s
string facts           # JSON object: elapsed, duration, paused, robot stopped, stalled, goal
                       # phase, stage rates, failures, drops, deadline misses
string[] layers        # the animation layers contributing now (L0-L5 and user layers)
string[] names         # the robot's DOF names
float64[] positions    # what the robot does now, per DOF (rad, m or 0-1 as the model says)
