#!/usr/bin/env bash
# End to end: endo-twin runs the twin_probe sketch behind a pty; `endo send` / `endo run` talk
# to it as to a real board and must report replies, errors, silence and absence with the
# documented exit codes (0 ok, 1 error reply, 3 disconnected, 4 timeout, 5 cannot open).
# Usage: cli_serial.sh ENDO ENDO_TWIN FIRMWARE_ELF
set -u
endo=$1
twin=$2
elf=$3
dir=$(mktemp -d)
link=$dir/tty
fails=0
trap 'kill $twin_pid 2>/dev/null; wait $twin_pid 2>/dev/null; rm -rf "$dir"' EXIT

"$twin" "$elf" --builtin-robot --pty-link "$link" --reset-on-connect --time-scale 4 2>"$dir/twin.err" &
twin_pid=$!
for _ in $(seq 100); do [ -e "$link" ] && break; sleep 0.05; done
[ -e "$link" ] || { echo "endo-twin did not create $link"; cat "$dir/twin.err"; exit 1; }

check() {  # check NAME EXPECTED_RC EXPECTED_STDOUT_REGEX -- command...
  local name=$1 want_rc=$2 want_out=$3
  shift 4
  local out rc
  out=$("$@" 2>"$dir/err")
  rc=$?
  if [ "$rc" -ne "$want_rc" ] || ! grep -Eq -- "$want_out" <<<"$out"; then
    echo "FAIL $name: rc=$rc (want $want_rc), stdout:"; echo "$out"; echo "stderr:"; cat "$dir/err"
    fails=$((fails + 1))
  else
    echo "ok   $name"
  fi
}

check send-ok 0 '^ok hello$' -- "$endo" send "$link" "echo hello"
check send-many 0 '^ok 121$' -- "$endo" send "$link" "pwm 0 300" "read 254"
check send-error 1 '^error: unknown command' -- "$endo" send "$link" "frobnicate"
printf '# comment\n\necho one\npwm 1 250\nwrong\necho not-sent\n' >"$dir/script.txt"
check run-stops-at-error 1 '^> wrong$' -- "$endo" run "$link" "$dir/script.txt"
if grep -q "not-sent" <<<"$("$endo" run "$link" "$dir/script.txt" 2>/dev/null)"; then
  echo "FAIL run-stops-at-error: a line after the error was sent"; fails=$((fails + 1))
fi
check run-keep-going 1 '^ok not-sent$' -- "$endo" run --keep-going "$link" "$dir/script.txt"
printf 'echo a\necho b\n' >"$dir/good.txt"
check run-ok 0 '^ok b$' -- "$endo" run "$link" "$dir/good.txt"
check absent 5 '' -- "$endo" send "$dir/no-such-port" "echo x"

# Silence: stop the simulation (SIGSTOP) and ask; the reply never comes.
kill -STOP $twin_pid
check silent 4 '' -- "$endo" send --no-boot-wait --timeout-ms 300 "$link" "echo x"
kill -CONT $twin_pid

# Unplugged: the twin exits while a console is connected.
# stdin is a FIFO held open read-write here: it never ends, so only the hang-up ends connect.
mkfifo "$dir/stdin"
exec 7<>"$dir/stdin"
( sleep 1; kill $twin_pid ) &
check unplugged 3 '' -- sh -c "exec \"$endo\" connect \"$link\" <\"$dir/stdin\""
wait
exec 7>&-

[ "$fails" -eq 0 ] && echo "all passed" || echo "$fails failed"
exit $((fails > 0))
