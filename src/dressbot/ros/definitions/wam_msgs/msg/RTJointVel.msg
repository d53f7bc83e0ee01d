# Real-time joint velocity command of the WAM (wam/jnt_vel_cmd), as in barrett-ros-pkg's wam_msgs
# (md5sum 9b1dee67c9ae4d5adf87be09d4bf02ef); [rad/s], base to tip.
float32[] velocities
