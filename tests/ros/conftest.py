"""ROS tests start their own master on a free loopback port (tests/sim/robot_backends.ros_session)."""
