# One individual of a run: the behavior table's actuator bits, rows in index order.
string run_id          # the run this genome belongs to; nodes ignore other runs
uint32 generation      # generation in which this genome was born (0 = initial population)
uint32 index           # position of the genome among that generation's evaluations
uint8[] bits           # G = 2^n * m values, each 0 or 1 (row-major: row 0's m bits first)
uint8[] episodes       # in a request: the episodes to simulate, ascending (empty: all of the task's)
