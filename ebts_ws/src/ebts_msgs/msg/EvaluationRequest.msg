# Work sent by the coordinator to one worker: genomes to evaluate on the run's task.
string run_id          # the run; a worker that does not know it answers with an error status
string worker_id       # the worker this request is assigned to; others ignore it
uint64 request_id      # unique within the run; echoed in the result
Genome[] genomes       # the genomes to evaluate
uint8[] signature      # HMAC-SHA256 under the run key of this message with signature empty (empty: unsigned); docs/networking.md, "Signed traffic"
