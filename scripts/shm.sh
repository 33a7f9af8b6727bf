#!/usr/bin/env bash
# The iceoryx RouDi daemon that DDS shared memory needs (`--shm` of sail
# server, client, rollout and monitor; docs/dds.md, "Shared memory"), for
# this host: started with protocol/config/iceoryx-roudi.toml, stopped by the
# PID it wrote. `sail eval --shm` and every other command use the one that
# runs (none of them starts one: a stopping RouDi ends every process still
# using it).
#
# usage: scripts/shm.sh start|stop|status [pid file]   (default /tmp/sail-roudi.pid)
#   start   start iox-roudi unless one serves this host; waits until it is ready
#   stop    stop the one this script started (SIGTERM, then SIGKILL after 10 s).
#           RouDi sends SIGTERM to every process still using it: stop it after
#           the servers and clients.
#   status  say whether a RouDi serves this host (exit 0) or not (exit 1)
set -euo pipefail

cmd=${1:-}
pid_file=${2:-/tmp/sail-roudi.pid}
root=$(cd "$(dirname "$0")/.." && pwd)
config=$root/protocol/config/iceoryx-roudi.toml
log=${pid_file%.pid}.log

# A RouDi serves the host when a datagram socket is bound to /tmp/roudi
# (a socket file left by a dead one has none).
serving() {
  ss -xaH 2>/dev/null | awk '$1 == "u_dgr" && $5 == "/tmp/roudi" { found = 1 } END { exit !found }'
}

case "$cmd" in
  start)
    if serving; then
      echo "shm: a RouDi already serves this host (left alone)"
      exit 0
    fi
    command -v iox-roudi >/dev/null || {
      echo "shm: iox-roudi is not installed (apt-get install iceoryx)" >&2
      exit 1
    }
    setsid iox-roudi --config-file "$config" --log-level warning >"$log" 2>&1 </dev/null &
    echo $! >"$pid_file"
    for _ in $(seq 100); do
      if serving; then
        echo "shm: RouDi started (pid $(cat "$pid_file"), log $log)"
        exit 0
      fi
      kill -0 "$(cat "$pid_file")" 2>/dev/null || break
      sleep 0.1
    done
    echo "shm: RouDi did not come up; its log ($log):" >&2
    cat "$log" >&2
    exit 1
    ;;
  stop)
    [ -f "$pid_file" ] || {
      echo "shm: no $pid_file: this script started no RouDi" >&2
      exit 1
    }
    pid=$(cat "$pid_file")
    if kill -0 "$pid" 2>/dev/null && grep -q iox-roudi "/proc/$pid/cmdline" 2>/dev/null; then
      kill -TERM "$pid"
      for _ in $(seq 100); do
        kill -0 "$pid" 2>/dev/null || break
        sleep 0.1
      done
      kill -0 "$pid" 2>/dev/null && kill -KILL "$pid"
      echo "shm: RouDi (pid $pid) stopped"
    else
      echo "shm: RouDi (pid $pid) was not running"
    fi
    rm -f "$pid_file"
    ;;
  status)
    if serving; then
      echo "shm: a RouDi serves this host"
    else
      echo "shm: no RouDi serves this host"
      exit 1
    fi
    ;;
  *)
    sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//' >&2
    exit 2
    ;;
esac
