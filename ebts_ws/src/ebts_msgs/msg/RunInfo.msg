# Everything a worker needs to reproduce a run's evaluations; latched by the coordinator.
builtin_interfaces/Time stamp  # when the run started
string run_id          # unique id of the run
string task            # task name
uint32 agents          # number of agents (robots or fingertips)
uint32 genome_length   # G = 2^n * m
string task_params_json  # every task parameter, as a JSON object
string ga_params_json    # every GA parameter (population, elites, crossover, rates, seed...), as JSON
string ebts_version    # version of EBTS that runs the coordinator
uint8[] signature      # HMAC-SHA256 under the run key of this message with signature empty (empty: unsigned); docs/networking.md, "Signed traffic"
