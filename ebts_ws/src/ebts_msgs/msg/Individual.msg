# One evaluated genome of a run, as recorded by the coordinator (one per child per generation).
string run_id          # the run
uint32 generation      # generation in which it was born and evaluated
uint32 index           # its position in that generation's batch
uint8[] bits           # the genome, rows in index order
float64 fitness        # its fitness as reported (NaN, inf or negative = unusable)
EpisodeResult[] episodes  # per-episode detail
uint32[] row_usage     # visits per table row during its evaluation
string worker_id       # the worker whose answer counted (several, comma-separated, when episodes were shared out)
bool reused            # not simulated at all: every episode reused an archived one (each episode names its source)
uint32 reused_generation  # when reused: the generation ...
uint32 reused_index       # ... and index of the genome episode 0 came from
