# Lock step: the client asks the served robot to advance by dt seconds
# under the commands it published before this message. The counts are the
# messages published so far on each command topic: the server applies
# exactly those before it steps (topics are separate connections, so a
# command may arrive after the step that follows it).
uint32 seq
float64 dt
uint32 enable
uint32 stop
uint32 left
uint32 right
uint32 twist
uint32 goal
