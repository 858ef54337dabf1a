#!/usr/bin/env bash
# Samples the memory (VmRSS, VmHWM) and open file descriptors of a command and of every
# process it starts (children, grandchildren), every INTERVAL seconds, from /proc/<pid>/status
# and /proc/<pid>/fd. A measurement script run by hand, not by CI.
#
# Usage: tests/soak/sample.sh OUT.tsv INTERVAL -- COMMAND [ARGS...]
# e.g.   tests/soak/sample.sh rt-1h.tsv 60 -- target/release/railcosim launch launch/vehicle-mr.toml \
#            --set run.mode=realtime --set run.duration=3600 --quiet
#
# OUT.tsv gets one line per process and sample:
#   elapsed_s  pid  name  rss_kb  hwm_kb  fds
# where name is the node name for `railcosim node` processes (the argument after --name, or
# the process's comm) and `launcher` for COMMAND itself. A first sample is taken 5 s after the
# start (start-up), then every INTERVAL seconds, and a last one just before COMMAND exits
# is not guaranteed (the processes may be gone). The command's own output goes to OUT.tsv.log.
set -u
out=$1; interval=$2; shift 2
[ "$1" = "--" ] && shift
"$@" >"$out.log" 2>&1 &
root=$!
start=$(date +%s)
printf 'elapsed_s\tpid\tname\trss_kb\thwm_kb\tfds\n' >"$out"

descendants() { # pid -> itself and every descendant
    local p=$1
    echo "$p"
    for c in $(cat /proc/"$p"/task/*/children 2>/dev/null); do descendants "$c"; done
}

name_of() {
    local p=$1
    [ "$p" = "$root" ] && { echo launcher; return; }
    local args; args=$(tr '\0' ' ' </proc/"$p"/cmdline 2>/dev/null)
    local n; n=$(sed -n 's/.*--name[ =]\([^ ]*\).*/\1/p' <<<"$args")
    [ -n "$n" ] && echo "$n" || cat /proc/"$p"/comm 2>/dev/null
}

sample() {
    local now=$(( $(date +%s) - start ))
    for p in $(descendants "$root"); do
        [ -r /proc/"$p"/status ] || continue
        local rss hwm fds
        rss=$(awk '/^VmRSS:/ {print $2}' /proc/"$p"/status 2>/dev/null)
        hwm=$(awk '/^VmHWM:/ {print $2}' /proc/"$p"/status 2>/dev/null)
        fds=$(ls /proc/"$p"/fd 2>/dev/null | wc -l)
        printf '%s\t%s\t%s\t%s\t%s\t%s\n' "$now" "$p" "$(name_of "$p")" "${rss:-}" "${hwm:-}" "$fds" >>"$out"
    done
}

sleep 5
next=5
while kill -0 "$root" 2>/dev/null; do
    sample
    next=$(( next == 5 ? interval : next + interval ))
    while kill -0 "$root" 2>/dev/null && [ $(( $(date +%s) - start )) -lt "$next" ]; do sleep 1; done
done
wait "$root"
echo "exit status $?" >>"$out.log"
