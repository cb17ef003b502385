# Lock step: the served robot's state after step seq (0: before the first
# step), its time t in seconds (the robot's clock, bit for bit).
uint32 seq
float64 t
sensor_msgs/JointState joints
geometry_msgs/Pose2D base
geometry_msgs/Twist base_velocity
bool enabled
bool stopped
