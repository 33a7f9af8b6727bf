# The field layout of ROS 2 rosgraph_msgs/msg/Clock.
builtin_interfaces/Time clock
