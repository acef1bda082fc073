# One message of a session's bus in the form its recording writes (JSON), for a console on
# another machine: every field of every regard message, including those added later.
std_msgs/Header header
string topic       # the session's bus topic (/engagement, /runtime/health, ...)
float64 t          # session time of the message, s, publisher's session clock
string data        # the message as a JSON value, as the session's MCAP recording holds it
