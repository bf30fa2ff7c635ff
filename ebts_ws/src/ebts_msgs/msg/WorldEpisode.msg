# An episode a live world has finished: its score and how faithfully the agents kept pace.
std_msgs/Header header   # sim time at the end of the episode; frame_id = world
string task              # collective or hand
uint32 agents            # robots or fingertips
EpisodeResult result     # E1, E2, delivery frame and final distance, as the evaluator scores them
uint32 frames            # frames simulated
uint32 stale_frames      # frames in which some agent's command did not arrive in time (the previous one was reused)
uint32 inexact_commands  # drive commands that were not one of the table's wheel levels (snapped to the nearest)
