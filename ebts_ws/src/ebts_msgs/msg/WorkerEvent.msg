# Something that happened to a worker during a run, as the coordinator saw it.
uint8 JOINED = 0         # first heartbeat holding this run's parameters
uint8 LOST = 1           # no heartbeat within the timeout; its work was re-assigned
uint8 RETURNED = 2       # heartbeats again after being lost
uint8 LATE_RESULT = 3    # answered a request that had been re-assigned; ignored
uint8 ERROR_RESULT = 4   # answered with an error status; the genome is retried
uint8 SPAWNED = 5        # a local worker process started by the coordinator
uint8 EXITED = 6         # a local worker process ended
uint8 MALFORMED = 7      # an answer that does not fit its request (see detail); ignored: the request stays open until its timeout
uint8 FORGED = 8         # a message unsigned or not signed with the run key (see detail); ignored
uint8 PHYSICS = 9        # the run adopted this worker's physics fingerprint (detail: the fingerprint)
uint8 REFUSED = 10       # a worker whose physics fingerprint differs from the run's (detail: both); no work

builtin_interfaces/Time stamp  # when the coordinator noticed
string run_id          # the run
string worker_id       # the worker
uint8 event            # one of the constants above
string detail          # human-readable detail
