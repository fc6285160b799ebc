#!/bin/sh
# Used by run_cli.cmake (INTERRUPT=...): runs a tool and sends it a signal once its output
# shows it is at work, as a user's Ctrl-C would.
#   interrupt.sh SIGNAL REGEX TIMEOUT_S LOG EXE ARGS...
# Runs EXE ARGS with stdout and stderr into LOG; once LOG matches the extended regex REGEX
# (or after TIMEOUT_S seconds) sends SIGNAL (INT, TERM) to it; prints LOG; exits with the
# tool's exit code (so 130 after a handled SIGINT, as the tools document).
sig=$1
re=$2
timeout=$3
log=$4
shift 4
"$@" >"$log" 2>&1 &
pid=$!
polls=0
while ! grep -Eq "$re" "$log" 2>/dev/null; do
  kill -0 "$pid" 2>/dev/null || break
  polls=$((polls + 1))
  [ "$polls" -gt $((timeout * 10)) ] && break
  sleep 0.1
done
kill -s "$sig" "$pid" 2>/dev/null
wait "$pid"
rc=$?
cat "$log"
exit "$rc"
