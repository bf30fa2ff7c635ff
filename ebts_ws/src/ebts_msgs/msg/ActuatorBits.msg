# The actuator bits an agent's behavior table chose.
std_msgs/Header header # stamp of the sensor reading that produced them
string agent           # agent name
string[] names         # actuator bit names, table order
bool[] bits            # actuator bits, table order
uint32 row             # the table row that was applied
