# What 001's attention engine concludes about one guest at one tick.
string person_id
float64 phi                   # curiosity score (001 eq. (1)); 0 while the guest is not present
float64 theta                 # habituation factor in [0, 1] (001 eq. (2))
bool present                  # seen within the engine's lost-after time
bool familiar                 # the character knows this guest (001 §IV-B-1)
bool been_person_of_interest  # looked at during this visit
float64 distance_m            # nose to robot, m; NaN if unknown
