# The evaluation of one genome.
uint8 STATUS_OK = 0
uint8 STATUS_BAD_GENOME = 1     # wrong length or values other than 0/1; nothing was simulated
uint8 STATUS_UNKNOWN_RUN = 2    # the worker has no parameters for this run
uint8 STATUS_UNKNOWN_TASK = 3   # the worker cannot simulate the run's task with its parameters; see error
uint8 STATUS_FAILED = 4         # the simulation raised; see error

string run_id                   # the run
uint32 generation               # copied from the genome
uint32 index                    # copied from the genome
uint8 status                    # one of STATUS_*
string error                    # human-readable reason when status != STATUS_OK
float64 fitness                 # sum over episodes of e1 + e2 (NaN when status != STATUS_OK)
EpisodeResult[] episodes        # per-episode detail
uint32[] row_usage              # how often each table row was used over all episodes and agents
