# The attention engine's view of every guest at one tick (001 §IV-B).
std_msgs/Header header
float64 t                                  # time of the tick, s, publisher's session clock
regard_msgs/PersonAttention[] people
