# Heartbeat of a simulator worker.
uint8 STATE_IDLE = 0
uint8 STATE_BUSY = 1
uint8 STATE_STOPPING = 2

builtin_interfaces/Time stamp  # when the heartbeat was sent
string worker_id       # unique id of the worker (its worker_id parameter, or <host>-<pid>)
string hostname        # host the worker runs on
uint32 pid             # process id on that host
string[] tasks         # task names this worker can simulate
string[] runs          # runs whose parameters the worker holds (it can take their work)
string[] fingerprints  # physics fingerprint of each of runs, same order (docs/determinism.md, "Physics fingerprints")
uint8 state            # one of STATE_*
uint32 queued          # genomes received and not yet answered
uint64 evaluated       # genomes evaluated since the worker started
uint8[] signature      # HMAC-SHA256 under the run key of this message with signature empty (empty: unsigned); docs/networking.md, "Signed traffic"
