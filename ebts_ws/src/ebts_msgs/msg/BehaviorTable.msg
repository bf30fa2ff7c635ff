# A behavior table: sensor bits select a row, the row holds the actuator bits.
# Row index = sensor bits read as a binary number, the first sensor most significant.
string run_id          # run that produced the table ('' for a hand-made one)
string task            # task name, e.g. collective or hand
string[] sensors       # ordered sensor bit names, n of them
string[] actuators     # ordered actuator bit names, m of them
uint8[] genome         # 2^n * m values 0/1, row 0's m bits first
float64 fitness        # fitness of the table (NaN if unknown)
uint32 generation      # generation in which it was found
uint64 seed            # seed of the run
string readings_json   # the task model's structural readings it was evolved under, a JSON object ('' = not recorded: the first ones)
uint8[] signature      # HMAC-SHA256 under the run key of this message with signature empty (empty: unsigned); docs/networking.md, "Signed traffic"
