# End point of one Baxter limb in the robot's base frame (/robot/limb/<side>/endpoint_state):
# pose, twist and the robot's own estimate of the wrench on the end point.
# As in baxter_core_msgs (md5sum 44bea01d596ff699fa1447bec34167ac).
Header header
geometry_msgs/Pose   pose
geometry_msgs/Twist  twist
geometry_msgs/Wrench wrench
