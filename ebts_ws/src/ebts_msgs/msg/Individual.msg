# One evaluated genome of a run, as recorded by the coordinator (one per child per generation).
string run_id          # the run
uint32 generation      # generation in which it was born and evaluated
uint32 index           # its position in that generation's batch
uint8[] bits           # the genome, rows in index order
float64 fitness        # its fitness as reported (NaN, inf or negative = unusable)
EpisodeResult[] episodes  # per-episode detail
uint32[] row_usage     # visits per table row during its evaluation
string worker_id       # the worker whose answer counted
bool reused            # not simulated: it agrees on every used row with an evaluated genome, whose evaluation it has
uint32 reused_generation  # when reused: the generation ...
uint32 reused_index       # ... and index of that simulated genome
