# One step of a deployed behavior table: what an agent sensed, the row it selected and what it commanded.
std_msgs/Header header   # stamp of the sensor reading the step used; frame_id = the agent's frame
string agent             # the agent (its node's namespace, e.g. /robot1)
string[] sensor_names    # sensor bit names, table order
uint8[] sensor_bits      # the sensor bits, 0/1, table order (the first is the most significant bit of the row)
uint32 row               # the table row they selected
string[] actuator_names  # actuator bit names, table order
uint8[] actuator_bits    # the row's actuator bits, 0/1, table order
bool stopped             # true when the agent commanded a stop instead (no complete sensor input in time)
