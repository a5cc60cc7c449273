# How the assistance node's commands met the ticks of one episode (docs/topics.md,
# "One commander per episode"); sa_qd_worker.ros.stepping_record.SteppingRecord.
uint32 ticks                   # control ticks the arm advanced
uint32 commands                # commands received on the command topic
uint32 ticks_without_command   # ticks advanced with no new command (wall-clock: the last one held)
uint32 late_commands           # commands not stamped on the tick they answer (TwistStamped), or queued for a later tick
uint32 largest_gap             # longest run of consecutive ticks without a new command
uint32 extra_commands          # lockstep: commands beyond one per control period (queued for a later tick)
uint32 publishers              # most publishers of the command topic on the graph during the episode
int64 last_command_tick        # tick answered by the last command taken (-1: none)
