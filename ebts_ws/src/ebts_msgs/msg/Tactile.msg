# The normal forces a fingertip's tactile elements feel (common_interfaces has no tactile message).
std_msgs/Header header # stamp of the reading; frame_id = the fingertip's frame
string[] names         # element names, in the order of the table's tactile fields (left, center, right)
float64[] normal_forces  # summed normal force on each element [N], >= 0
