# The field layout of ROS 2 std_msgs/msg/Header.
builtin_interfaces/Time stamp
string frame_id
