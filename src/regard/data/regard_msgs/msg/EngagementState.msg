# Everyone's engagement after one frame (002's engagement HMM).
std_msgs/Header header
float64 t                                  # time of the frame, s, publisher's session clock
regard_msgs/PersonEngagement[] people
