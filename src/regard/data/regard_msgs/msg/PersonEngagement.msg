# One person's engagement after a frame, from 002's engagement HMM (regard.engagement.detection).
string person_id
string state          # the decided state: engaged or disengaged
float64 p_engaged     # filtered P(engagement | observations so far), [0, 1]
float64 since         # when the current state began, s, publisher's session clock
bool visible          # whether the person was observed in this frame
