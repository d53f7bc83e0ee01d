# Command to a Baxter end effector (/robot/end_effector/<side>_gripper/command), as in baxter_core_msgs.
# (No comments on the string constant lines: their values run to the end of the line.)
uint32 id
string command
string   CMD_NO_OP           = no_op
string   CMD_SET             = set
string   CMD_CONFIGURE       = configure
string   CMD_REBOOT          = reboot
string   CMD_RESET           = reset
string   CMD_CALIBRATE       = calibrate
string   CMD_CLEAR_CALIBRATION = clear_calibration
string   CMD_PREPARE_TO_GRIP = prepare_to_grip
string   CMD_GRIP            = grip
string   CMD_RELEASE         = release
string   CMD_GO              = go
string   CMD_STOP            = stop
# JSON arguments
string args
# returned in the state when the command is handled
string sender
uint32 sequence
