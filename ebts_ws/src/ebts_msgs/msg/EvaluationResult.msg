# A worker's answer to one EvaluationRequest.
string run_id          # the run
string worker_id       # the worker that evaluated
uint64 request_id      # the request answered
Fitness[] results      # one per genome of the request, same order
float64 eval_seconds   # wall time the worker spent simulating this request
uint8[] signature      # HMAC-SHA256 under the run key of this message with signature empty (empty: unsigned); docs/networking.md, "Signed traffic"
