# Per world: reset / start / stop requests.
uint64 request_id
byte action  # 0 reset (with seed), 1 start, 2 stop
uint64 seed
