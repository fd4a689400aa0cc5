#!/usr/bin/env python3
"""What the control loop waited on, from a kernel trace of `cwa bench loop`.

Record (as root; perf from Debian's `linux-perf`):

    perf record -a -e sched:sched_switch,sched:sched_wakeup \
        -e timer:hrtimer_start,timer:hrtimer_expire_entry \
        -o loop.data -- cwa bench loop --seconds 10
    perf script -i loop.data -F comm,tid,cpu,time,event,trace \
        | python3 scripts/loop_trace.py

For each loop thread (`bench-live-loop`, `bench-bare-loop`; other thread
names as arguments) and each of its wake-ups: how late the timer fired
(the hrtimer's expiry `now` minus the `expires` the thread asked for, both
on CLOCK_MONOTONIC) and how long from the expiry to the thread running
(perf's clock), with what the CPU was running at each; the six worst.
Then every switch-out of a loop thread that is not its period sleep (no
timer armed since it last ran): a lock, a futex, a page fault, a blocking
call or a preemption.
"""
import collections
import re
import sys

NAMES = sys.argv[1:] or ["bench-live-loop", "bench-bare-loop"]
LINE = re.compile(r"^\s*(.+?)\s+(\d+)\s+\[(\d+)\]\s+([\d.]+):\s+(\S+):\s+(.*)$")
KV = re.compile(r"(\w+)=(\S+)")


def quantile(values, p):
    v = sorted(values)
    return v[min(len(v) - 1, int(p * len(v)))] if v else float("nan")


def main():
    timers = {}  # hrtimer -> (tid, expires)
    pending = {}  # tid -> (expiry time, lateness ns, interrupted comm, cpu)
    names = {}
    wakeups = collections.defaultdict(list)
    armed, last_in = {}, {}
    switch_outs = collections.Counter()
    other_waits = collections.defaultdict(list)
    for line in sys.stdin:
        m = LINE.match(line)
        if not m:
            continue
        comm, tid, cpu, t, event, rest = m.groups()
        tid, t = int(tid), float(t)
        if comm in NAMES:
            names[tid] = comm
        f = dict(KV.findall(rest))
        if event == "timer:hrtimer_start":
            if f.get("function") == "hrtimer_wakeup" and comm in NAMES:
                timers[f["hrtimer"]] = (tid, int(f["expires"]))
                armed[tid] = True
        elif event == "timer:hrtimer_expire_entry":
            owner = timers.pop(f.get("hrtimer"), None)
            if owner:
                pending[owner[0]] = (t, int(f["now"]) - owner[1], comm, int(cpu))
        elif event == "sched:sched_switch":
            prev, nxt = int(f["prev_pid"]), int(f["next_pid"])
            if f["prev_comm"] in NAMES:
                switch_outs[prev] += 1
                if not armed.get(prev):
                    ran = t - last_in.get(prev, t)
                    other_waits[prev].append((t, f["prev_state"], f["next_comm"], ran))
                armed[prev] = False
            last_in[nxt] = t
            if nxt in pending:
                te, late, interrupted, c = pending.pop(nxt)
                wakeups[nxt].append((late / 1e3, (t - te) * 1e6, interrupted, f["prev_comm"], c, te))
    if not wakeups:
        sys.exit(
            "loop_trace.py: no wake-up of " + ", ".join(NAMES) + " in the input; it wants "
            "`perf script -F comm,tid,cpu,time,event,trace` of a trace recorded with the four "
            "tracepoints above around `cwa bench loop`"
        )
    for tid, rows in wakeups.items():
        print(
            f"{names.get(tid, '?')} tid {tid}: {len(rows)} wake-ups; timer late p50 "
            f"{quantile([r[0] for r in rows], .5):.0f} p99 {quantile([r[0] for r in rows], .99):.0f} us; "
            f"wake-to-run p50 {quantile([r[1] for r in rows], .5):.0f} p99 "
            f"{quantile([r[1] for r in rows], .99):.0f} us"
        )
        for late, run, interrupted, prev, c, te in sorted(rows, key=lambda r: r[0] + r[1], reverse=True)[:6]:
            print(
                f"   {te:.6f} cpu{c} timer late {late:8.0f} us (interrupted {interrupted}), "
                f"wake-to-run {run:7.0f} us (after {prev})"
            )
    for tid, n in switch_outs.items():
        w = other_waits[tid]
        print(f"{names.get(tid, '?')} tid {tid}: {n} switch-outs, {len(w)} not the period sleep")
        for t, state, nxt, ran in w[:8]:
            print(f"   {t:.6f} state {state} -> {nxt}, after running {ran * 1e6:.0f} us")


if __name__ == "__main__":
    main()
