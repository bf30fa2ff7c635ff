# Outcome of one episode (one goal or one initial object position) of an evaluation.
uint32 episode         # episode index, 0..7 for the paper's 8 goals / positions
float64 e1             # transport accuracy K1 / max(d, d_min)
float64 e2             # transport efficiency K2 / t, 0 when not delivered or not kept in the goal
int32 delivery_frame   # frame at which the object entered the goal area; -1 if it did not count
float64 final_distance # object-to-goal distance at the end of the evaluation frames [px]
uint32[] row_usage     # visits per table row during this episode (all agents, all frames)
# behaviour the paper describes, counted over the episode's frames (ebts_ga.core.tasks.Behaviour; 0 for the other task)
uint32 robot_contact_frames  # collective: frames ending with two robots touching
uint32 obstruction_frames    # collective: robot-frames in which another robot was in the way of a robot's move
uint32 grasp_frames          # hand: frames in which two or more fingertips touch the object from opposite sides
bool reused            # not simulated: the episode agreed on every row it used with an archived simulation ...
uint32 reused_generation  # ... of genome reused_index of generation reused_generation, whose outcome it has
uint32 reused_index
