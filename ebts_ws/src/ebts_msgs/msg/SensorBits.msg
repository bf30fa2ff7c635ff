# The Boolean sensor vector of one agent, as its behavior table reads it.
std_msgs/Header header # stamp of the reading; frame_id = the agent's frame
string agent           # agent name
string[] names         # sensor bit names, table order
bool[] bits            # sensor bits, table order (first = most significant in the row index)
