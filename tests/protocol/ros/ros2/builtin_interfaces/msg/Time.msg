# The field layout of ROS 2 builtin_interfaces/msg/Time.
int32 sec
uint32 nanosec
