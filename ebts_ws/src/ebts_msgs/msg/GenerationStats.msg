# Statistics of one completed generation.
string run_id          # the run
uint32 generation      # generation number (0 = initial population)
float64 best           # best fitness in the population
float64 mean           # mean fitness of the population
float64 worst          # worst fitness in the population
float64 std            # standard deviation of the population's fitness
uint64 evaluations     # evaluations spent so far in the run (trials)
uint64 simulations     # of those, simulated on at least one episode (docs/evolution.md, "Evaluation skipping")
uint64 simulated_episodes  # episodes simulated so far (the others reused an archived episode)
float64 log2_search_space  # log2 of the number of possible tables, 2^G -> G
float64 elapsed_s      # wall time since the run started
float64 evals_per_s    # evaluation rate over this generation
uint32 workers_alive   # workers heard from within the heartbeat timeout
